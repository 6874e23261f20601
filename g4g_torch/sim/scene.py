"""The MuJoCo scene of the disturbance test: one hand, one free object, built once per pair.

:func:`build_scene` turns the hand's own model file (the MJCF the optimiser reads,
``HandConfig.model_path``) and an :class:`~g4g_torch.objects.ObjectModel` into one
:class:`mujoco.MjModel` that every sample of that (hand, object) pair reuses:

- the hand's base body becomes a mocap body (the base is fixed at each sample's grasp pose
  through ``mocap_pos`` / ``mocap_quat``; a free joint on the base is removed);
- every independent hand joint gets a position actuator (the model's own where it has one)
  with the PD gains ``kp``, ``kv``, clamped at the joint's effort limit; mimic joints follow
  their parents through the model's joint equalities;
- the object is a free body whose frame sits at its centre of mass, with collision geometry
  from its convex decomposition (:func:`collision_pieces`) and an explicit inertial:
  mass = density x volume, inertia of the same solid;
- gravity 0, the ``discrete`` integrator (implicit in both the PD stiffness and damping),
  elliptic friction cones and MuJoCo's auto-reset disabled, so that an unstable step shows as
  a non-finite state (a failure) rather than being silently reset.

Contact parameters (friction, solref, solimp) are set on the compiled model by
:func:`set_contact`, so that the protocols, which differ in friction only, share one model.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import mujoco
import numpy as np
import trimesh

__all__ = ["SimError", "SimWarning", "Scene", "build_scene", "collision_pieces", "mass_properties",
           "set_contact", "joint_efforts", "OBJECT_BODY", "EFFORT_LIMITS"]

#: name of the object's body (and prefix of its geoms) in the scene
OBJECT_BODY = "g4g_object"

#: Effort limits (N m) of the shipped hands' joints, as D(R,O)'s URDFs give them (Isaac Gym
#: clamps its position drive there). Keys: robot name -> {joint name or "*": limit}.
EFFORT_LIMITS: Dict[str, Dict[str, float]] = {
    "barrett": {"*": 30.0},
    "allegro": {"*": 10.0},
    "leap": {"*": 0.95},
    "shadow": {"*": 2.0, "rh_WRJ2": 10.0, "rh_WRJ1": 30.0, "rh_THJ5": 5.0, "rh_THJ4": 3.0,
               "rh_THJ3": 2.0, "rh_THJ2": 2.0, "rh_THJ1": 1.0},
}


class SimError(ValueError):
    """A hand or object the simulator cannot use; the message names the file and the value."""


class SimWarning(UserWarning):
    """Simulation proceeds with a weaker substitute (e.g. the convex hull as collision geometry)."""


@dataclass
class Scene:
    """A compiled scene and the indices into it.

    Attributes:
        model: the compiled model (friction etc. are changed in place by :func:`set_contact`).
        joint_names: the hand's independent joints (``HandConfig.joint_names``), the order of
            the joint part of a grasp qpos.
        all_joint_names: every 1-DoF hand joint, mimic joints included (the kinematic tree's
            ``joint_names``), with ``mimic_matrix`` / ``mimic_offset`` mapping the first to these.
        hand_qposadr: (J_all,) qpos address of each of ``all_joint_names``.
        act_joint: (nu,) index into ``joint_names`` of the joint each actuator drives.
        mocap_id: mocap index of the hand base.
        obj_body: body id of the object; ``obj_qposadr`` / ``obj_dofadr`` address its free joint.
        obj_com: (3,) centre of mass in the object's frame (m) — the body origin at rest.
        mass: object mass (kg) = density x volume; ``volume`` in m^3; ``inertia`` (3, 3) about
            the centre of mass, object axes.
        hand_geoms / obj_geoms: geom ids of the hand's colliding geoms and of the object's pieces.
        pieces_source: where the collision pieces came from ("pieces", "coacd" or "hull").
        effort: (nu,) force limit of each actuator (N m).
    """

    model: mujoco.MjModel
    joint_names: List[str]
    all_joint_names: List[str]
    mimic_matrix: np.ndarray
    mimic_offset: np.ndarray
    hand_qposadr: np.ndarray
    act_joint: np.ndarray
    mocap_id: int
    obj_body: int
    obj_qposadr: int
    obj_dofadr: int
    obj_com: np.ndarray
    mass: float
    volume: float
    inertia: np.ndarray
    hand_geoms: np.ndarray
    obj_geoms: np.ndarray
    pieces_source: str
    effort: np.ndarray
    source: str = ""
    _friction: Optional[float] = field(default=None, repr=False)


# ----------------------------------------------------------------------------- object geometry


def collision_pieces(obj) -> tuple:
    """The object's convex collision pieces (list of Trimesh, object frame, m) and their source.

    The pieces the object carries (``coacd_allinone.obj`` beside a mesh, a built-in's exact
    pieces), else a CoACD decomposition made here when the ``coacd`` package is installed,
    else the convex hull with a :class:`SimWarning`.
    """
    if obj.convex_pieces:
        return list(obj.convex_pieces), "pieces"
    label = obj.path or obj.name
    if obj.mesh.is_convex:
        return [obj.mesh.convex_hull], "hull"
    try:
        import coacd  # noqa: F401  (optional dependency)

        parts = obj.mesh.convex_decomposition()
        parts = parts if isinstance(parts, list) else [parts]
        parts = [p if isinstance(p, trimesh.Trimesh) else trimesh.Trimesh(**p) for p in parts]
        if parts:
            return parts, "coacd"
    except ImportError:
        pass
    except Exception as exc:  # pragma: no cover - decomposition failures vary
        warnings.warn(f"{label}: convex decomposition failed ({type(exc).__name__}: {exc})", SimWarning,
                      stacklevel=2)
    beside = f"no {Path(obj.path).parent / 'coacd_allinone.obj'}" if obj.path else "no pieces"
    warnings.warn(f"{label}: no convex decomposition ({beside}, and the coacd package is not installed); "
                  "simulating its convex hull, which fills the object's concavities", SimWarning, stacklevel=2)
    return [obj.mesh.convex_hull], "hull"


def _solid_properties(meshes: Sequence[trimesh.Trimesh]):
    """(volume, com (3,), inertia (3,3) about com at unit density) of the union of disjoint solids."""
    vols, coms, inertias = [], [], []
    for p in meshes:
        mp = trimesh.triangles.mass_properties(p.triangles, density=1.0, skip_inertia=False)
        v = float(mp["volume"])
        if v < 0:  # inverted winding
            mp = trimesh.triangles.mass_properties(p.triangles[:, ::-1], density=1.0, skip_inertia=False)
            v = float(mp["volume"])
        vols.append(v)
        coms.append(np.asarray(mp["center_mass"], dtype=np.float64))
        inertias.append(np.asarray(mp["inertia"], dtype=np.float64))
    V = float(sum(vols))
    c = sum(v * k for v, k in zip(vols, coms)) / V
    I = np.zeros((3, 3))
    for v, k, Ii in zip(vols, coms, inertias):
        d = k - c
        I += Ii + v * (d @ d * np.eye(3) - np.outer(d, d))
    return V, c, I


def mass_properties(obj, density: float):
    """(mass kg, volume m^3, com (3,), inertia (3, 3) about com) of the object.

    The volume is ``obj.volume`` (the watertight mesh, else the sum of the convex pieces, else
    the hull), the mass ``density * obj.volume``; the centre of mass and the inertia are those
    of the same solid, scaled to that mass.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        volume = float(obj.volume)
    if obj.is_watertight:
        solids = [obj.mesh]
    elif obj.convex_pieces:
        solids = list(obj.convex_pieces)
    else:
        solids = [obj.mesh.convex_hull]
    V, c, I = _solid_properties(solids)
    mass = float(density) * volume
    return mass, volume, c, I * (mass / V)


# ----------------------------------------------------------------------------- the scene


def joint_efforts(robot: str, joints: Sequence[str], model: mujoco.MjModel, jids: Sequence[int],
                  default: float) -> np.ndarray:
    """Effort limit of each joint: the shipped hand's table, else the model's actuator force
    range (``actuatorfrcrange`` of the joint), else ``default``."""
    table = EFFORT_LIMITS.get(robot)
    out = []
    for name, j in zip(joints, jids):
        if table is not None:
            out.append(float(table.get(name, table["*"])))
            continue
        lo, hi = model.jnt_actfrcrange[j]
        if model.jnt_actfrclimited[j] and hi > 0:
            out.append(float(min(hi, -lo)))
        else:
            out.append(float(default))
    return np.asarray(out)


def _load_spec(model_path: Path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_file(str(model_path))
    except Exception as exc:
        msg = " ".join(str(exc).strip().splitlines())
        raise SimError(f"{model_path}: MuJoCo could not read the model for simulation: {msg}") from None


def build_scene(hand_cfg, obj, *, density: float = 500.0, kp: float = 1000.0, kv: float = 200.0,
                timestep: float = 0.002, default_effort: float = 5.0, effort: Optional[float] = None,
                impratio: float = 10.0, armature: float = 0.1) -> Scene:
    """Compile the scene of one (hand, object) pair. See the module docstring.

    Args:
        hand_cfg: a :class:`~g4g_torch.hand.config.HandConfig`; its ``model_path`` is simulated.
        obj: a :class:`~g4g_torch.objects.ObjectModel`, placed at the identity pose.
        density: object density (kg/m^3).
        kp, kv: PD gains of every finger joint (N m / rad, N m s / rad).
        effort: one force limit for every actuator, or None for :func:`joint_efforts`.
        armature: added to every hand joint's armature (kg m^2). With the force clamp the PD's
            damping acts explicitly; without this rotor inertia a saturated finger chatters
            (kv h / I >> 1). With 0.1 a free finger tracks the ideal clamped PD response.
    """
    model_path = Path(hand_cfg.model_path)
    spec = _load_spec(model_path)
    tree = hand_cfg.tree
    joints = list(hand_cfg.joint_names)
    all_joints = list(tree.joint_names)

    base = spec.body(hand_cfg.base)
    if base is None:
        raise SimError(f"{model_path}: base body {hand_cfg.base!r} not found")
    if base.parent is None or base.parent.name != spec.worldbody.name:
        raise SimError(f"{model_path}: base body {hand_cfg.base!r} is not a child of the world body; "
                       "the simulator fixes the base as a mocap body, which must hang from the world")
    for j in list(base.joints):
        if j.type == mujoco.mjtJoint.mjJNT_FREE:
            spec.delete(j)
        else:
            raise SimError(f"{model_path}: base body {hand_cfg.base!r} has a {j.type} joint {j.name!r}")
    base.mocap = True
    base.pos = [0, 0, 0]
    base.quat = [1, 0, 0, 0]

    # actuators: keep the model's joint actuators on independent joints, add the missing ones,
    # drop everything else (tendon / site actuators would fight the protocol's PD)
    have = {}
    for a in list(spec.actuators):
        tgt = a.target
        if a.trntype == mujoco.mjtTrn.mjTRN_JOINT and tgt in joints and tgt not in have:
            have[tgt] = a
        else:
            warnings.warn(f"{model_path}: actuator {a.name!r} (on {tgt!r}) is not a joint actuator of an "
                          "independent joint; the simulator removes it", SimWarning, stacklevel=2)
            spec.delete(a)
    for jn in joints:
        if jn not in have:
            a = spec.add_actuator(name=f"g4g_pd_{jn}", target=jn, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            a.set_to_position(kp=kp, kv=kv)
            have[jn] = a

    # the object: a free body whose origin is its centre of mass
    mass, volume, com, inertia = mass_properties(obj, density)
    pieces, source = collision_pieces(obj)
    ob = spec.worldbody.add_body(name=OBJECT_BODY, pos=com.tolist())
    ob.add_freejoint(name=OBJECT_BODY + "_free")
    ob.explicitinertial = True
    ob.mass = mass
    ob.ipos = [0, 0, 0]
    ob.iquat = [1, 0, 0, 0]
    ob.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    for i, p in enumerate(pieces):
        mname = f"{OBJECT_BODY}_mesh{i}"
        mesh = spec.add_mesh(name=mname)
        mesh.uservert = (np.asarray(p.vertices, dtype=np.float64) - com).ravel().tolist()
        mesh.userface = np.asarray(p.faces, dtype=np.int32).ravel().tolist()
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
        ob.add_geom(name=f"{OBJECT_BODY}_piece{i}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mname,
                    mass=0.0, rgba=[0.8, 0.5, 0.3, 1])
    try:
        m = spec.compile()
    except Exception as exc:
        msg = " ".join(str(exc).strip().splitlines())
        raise SimError(f"{model_path}: MuJoCo could not compile the simulation scene with object "
                       f"{obj.name!r}: {msg}") from None

    # options
    m.opt.timestep = float(timestep)
    m.opt.gravity[:] = 0.0
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    m.opt.impratio = float(impratio)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET

    def jid(n):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)

    all_ids = [jid(n) for n in all_joints]
    if min(all_ids) < 0:
        missing = [n for n, i in zip(all_joints, all_ids) if i < 0]
        raise SimError(f"{model_path}: joints {missing} of the kinematics are not in the simulated model")
    act_joint = np.array([joints.index(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.actuator_trnid[a, 0])))
                          for a in range(m.nu)], dtype=np.int64)
    ind_ids = [jid(n) for n in joints]
    eff_j = (np.full(len(joints), float(effort)) if effort is not None else
             joint_efforts(hand_cfg.name, joints, m, ind_ids, default_effort))
    eff = eff_j[act_joint]
    # the stiff PD: force = kp (target - q) - kv qdot, clamped at the effort limit
    m.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
    m.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
    m.actuator_gainprm[:] = 0.0
    m.actuator_biasprm[:] = 0.0
    m.actuator_gainprm[:, 0] = kp
    m.actuator_biasprm[:, 1] = -kp
    m.actuator_biasprm[:, 2] = -kv
    m.actuator_gear[:] = 0.0
    m.actuator_gear[:, 0] = 1.0
    m.actuator_dyntype[:] = mujoco.mjtDyn.mjDYN_NONE
    m.actuator_forcelimited[:] = 1
    m.actuator_forcerange[:, 0] = -eff
    m.actuator_forcerange[:, 1] = eff
    m.jnt_actfrclimited[:] = 0
    for j in all_ids:
        m.dof_armature[m.jnt_dofadr[j]] += float(armature)
    for a in range(m.nu):  # targets within the joint's range
        j = int(m.actuator_trnid[a, 0])
        m.actuator_ctrllimited[a] = 1
        m.actuator_ctrlrange[a] = m.jnt_range[j] if m.jnt_limited[j] else [-1e6, 1e6]

    obj_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    base_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, hand_cfg.base)
    obj_geoms = np.flatnonzero(m.geom_bodyid == obj_body)
    # hand geoms: everything in the base's subtree that collides at all
    in_hand = np.zeros(m.nbody, dtype=bool)
    for b in range(m.nbody):
        k = b
        while k > 0 and k != base_id:
            k = int(m.body_parentid[k])
        in_hand[b] = k == base_id
    colliding = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
    hand_geoms = np.flatnonzero(in_hand[m.geom_bodyid] & colliding)
    if hand_geoms.size == 0:
        raise SimError(f"{model_path}: the hand has no colliding geoms (contype / conaffinity all 0)")
    # the object collides with every colliding hand geom
    m.geom_contype[obj_geoms] = int(np.bitwise_or.reduce(m.geom_conaffinity[hand_geoms])) or 1
    m.geom_conaffinity[obj_geoms] = int(np.bitwise_or.reduce(m.geom_contype[hand_geoms])) or 1

    jnt_obj = int(m.body_jntadr[obj_body])
    return Scene(model=m, joint_names=joints, all_joint_names=all_joints,
                 mimic_matrix=np.asarray(tree.mimic_matrix, dtype=np.float64),
                 mimic_offset=np.asarray(tree.mimic_offset, dtype=np.float64),
                 hand_qposadr=np.array([m.jnt_qposadr[j] for j in all_ids], dtype=np.int64),
                 act_joint=act_joint, mocap_id=int(m.body_mocapid[base_id]), obj_body=obj_body,
                 obj_qposadr=int(m.jnt_qposadr[jnt_obj]), obj_dofadr=int(m.jnt_dofadr[jnt_obj]),
                 obj_com=np.asarray(com, dtype=np.float64), mass=mass, volume=volume, inertia=inertia,
                 hand_geoms=hand_geoms, obj_geoms=obj_geoms, pieces_source=source, effort=eff,
                 source=str(model_path.name))


def set_contact(scene: Scene, friction: float, *, torsional_length: float = 0.01,
                solref=(0.005, 1.0), solimp=(0.95, 0.99, 0.001)):
    """Contact parameters of every hand geom and object piece (in place).

    condim 4: sliding friction ``friction``, torsional ``friction * torsional_length`` (a
    contact patch of about ``torsional_length``), no rolling friction; ``solref`` (time
    constant, damping ratio) and ``solimp`` as given. MuJoCo combines two geoms' friction by
    the maximum, so hand-object contacts get exactly these values.
    """
    m = scene.model
    g = np.concatenate([scene.hand_geoms, scene.obj_geoms])
    m.geom_condim[g] = 4
    m.geom_friction[g, 0] = float(friction)
    m.geom_friction[g, 1] = float(friction) * float(torsional_length)
    m.geom_friction[g, 2] = 0.0
    m.geom_solref[g] = solref
    m.geom_solimp[g, :3] = solimp
    m.geom_solmix[g] = 1.0
    m.geom_margin[g] = 0.0
    m.geom_gap[g] = 0.0
    m.geom_priority[g] = 0
    scene._friction = float(friction)
