"""The D(R,O) disturbance test in MuJoCo, and a stricter variant.

A grasp is tested in simulation on the hand's own model file (the MJCF the optimiser used):

1. the hand base is fixed at the grasp pose (a mocap body), gravity is 0, the object is a free
   body of density 500 kg/m^3 at its planned pose, colliding through its convex decomposition;
2. the fingers start at D(R,O)'s pre-grasp (25 % of the way towards the opening limit) and
   are driven by a stiff PD (kp 1000 N m/rad, kv 200 N m s/rad, clamped at the joint's effort
   limit) towards the squeeze target (15 % of the way towards the closing limit); see
   :mod:`g4g_torch.sim.controller`;
3. 1 s of grasping, then a force of ``force_scale x mass`` N on the object's centre of mass,
   1 s each, along +x, +y, +z, -x, -y, -z (object / grasp frame).

Protocols (both computed by default, ``SimConfig.run_both``):

- ``dro`` (D(R,O)'s, kept as it is): friction 3.0, 0.5 x mass; success when the object's
  centre of mass ends at most 2 cm from where it was at the end of the grasp phase.
- ``strict`` (ours): friction 0.3, 2 x mass; success when the largest displacement during
  the six pushes (every step, not only the end, so opposite pushes cannot cancel) is at most
  2 cm and the largest rotation at most 15 deg, both from the pose at the end of the grasp
  phase, and the penetration at the grasp pose (before the simulation) at most 5 mm. How far
  the closing fingers moved the object (``grasp_disp``) is reported, not judged: under this
  PD the squeeze shifts most grasps by 2-3 cm while it settles them.

A state that goes non-finite (MuJoCo's auto-reset is disabled) is a failure.

Contacts (:func:`g4g_torch.sim.scene.set_contact`): condim 4, torsional friction
0.01 m x the sliding friction, no rolling friction, solref (0.005, 1), solimp
(0.95, 0.99, 0.001), no margin; elliptic cones, impratio 10, timestep 2 ms, the discrete
integrator.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import mujoco
import numpy as np

from g4g_torch.sim.controller import grasp_controls
from g4g_torch.sim.scene import Scene, SimError, build_scene, set_contact

__all__ = ["SimConfig", "SimResult", "PROTOCOLS", "grasp_controls", "evaluate",
           "simulate", "penetration_depth", "get_scene", "SimError"]

#: protocol name -> (friction, force scale)
PROTOCOLS: Dict[str, Tuple[float, float]] = {"dro": (3.0, 0.5), "strict": (0.3, 2.0)}

#: push directions, in order
DIRECTIONS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))


@dataclass
class SimConfig:
    """Settings of the disturbance test. The defaults are the protocols'."""

    protocol: str = "dro"  #: 'dro' or 'strict': which success ``SimResult.success`` reports
    force_scale: Optional[float] = None  #: force = force_scale x mass (N); None -> 0.5 dro, 2.0 strict
    friction: Optional[float] = None  #: None -> 3.0 dro, 0.3 strict
    run_both: bool = True  #: also simulate the other protocol (else its success is all False)
    density: float = 500.0  #: object density (kg/m^3)
    grasp_s: float = 1.0  #: grasping phase (s)
    push_s: float = 1.0  #: each push (s)
    directions: Tuple[Tuple[float, float, float], ...] = DIRECTIONS  #: push directions, in order
    timestep: float = 0.002  #: s
    kp: float = 1000.0  #: PD stiffness (N m / rad)
    kv: float = 200.0  #: PD damping (N m s / rad)
    effort: Optional[float] = None  #: one force limit (N m) for all joints; None -> the hand's limits
    default_effort: float = 5.0  #: limit for joints of hands without known limits (N m)
    armature: float = 0.1  #: rotor inertia added to every hand joint (kg m^2); keeps the clamped PD stable
    pregrasp_frac: float = 0.25  #: start this far towards the opening limit
    squeeze_frac: float = 0.15  #: PD target this far towards the closing limit
    torsional_length: float = 0.01  #: torsional friction = this x sliding friction (m)
    solref: Tuple[float, float] = (0.005, 1.0)
    solimp: Tuple[float, float, float] = (0.95, 0.99, 0.001)
    impratio: float = 10.0
    max_displacement_m: float = 0.02
    max_rotation_deg: float = 15.0
    max_penetration_m: float = 0.005  #: strict only
    chunk: int = 64  #: samples per rollout call (bounds memory)

    def __post_init__(self):
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"protocol {self.protocol!r}: expected one of {', '.join(PROTOCOLS)}")
        for k in ("density", "grasp_s", "push_s", "timestep", "kp", "kv", "default_effort"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"SimConfig.{k} {v!r}: must be a positive number")
        for k in ("force_scale", "friction", "effort"):
            v = getattr(self, k)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"SimConfig.{k} {v!r}: must be a non-negative number or None")

    def for_protocol(self, protocol: str) -> Tuple[float, float]:
        """(friction, force_scale) used when simulating ``protocol``: the explicit values apply to
        the chosen protocol only, the other runs at its own defaults."""
        f, s = PROTOCOLS[protocol]
        if protocol == self.protocol:
            f = f if self.friction is None else float(self.friction)
            s = s if self.force_scale is None else float(self.force_scale)
        return f, s


@dataclass
class SimResult:
    """Per-sample outcome; numpy arrays of shape (N,).

    ``displacement_m`` / ``rotation_deg`` are the chosen protocol's measure, both from the pose
    at the end of the grasp phase: for 'dro' to the end of the test, for 'strict' the largest
    during the pushes. ``grasp_displacement_m``: how far the grasp phase moved the object
    (chosen protocol). ``penetration_m``: deepest hand-object penetration at the grasp pose.
    """

    success: np.ndarray
    success_dro: np.ndarray
    success_strict: np.ndarray
    displacement_m: np.ndarray
    rotation_deg: np.ndarray
    penetration_m: np.ndarray
    grasp_displacement_m: Optional[np.ndarray] = None
    protocol: str = "dro"
    mass_kg: float = float("nan")
    seconds: float = 0.0
    details: Dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.success.shape[0])

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success)) if self.n else float("nan")

    @property
    def success_rate_dro(self) -> float:
        return float(np.mean(self.success_dro)) if self.n else float("nan")

    @property
    def success_rate_strict(self) -> float:
        return float(np.mean(self.success_strict)) if self.n else float("nan")


# ----------------------------------------------------------------------------- scenes

_SCENES: Dict[tuple, Scene] = {}


def get_scene(hand_cfg, obj, cfg: SimConfig) -> Scene:
    """The compiled scene of (hand, object) under ``cfg``'s model settings; cached per pair."""
    key = (str(hand_cfg.path), str(hand_cfg.model_path), id(obj), obj.name, cfg.density, cfg.kp, cfg.kv,
           cfg.timestep, cfg.effort, cfg.default_effort, cfg.impratio, cfg.armature)
    sc = _SCENES.get(key)
    if sc is None or sc._obj_ref is not obj:  # type: ignore[attr-defined]
        sc = build_scene(hand_cfg, obj, density=cfg.density, kp=cfg.kp, kv=cfg.kv, timestep=cfg.timestep,
                         default_effort=cfg.default_effort, effort=cfg.effort, impratio=cfg.impratio,
                         armature=cfg.armature)
        sc._obj_ref = obj  # type: ignore[attr-defined]
        if len(_SCENES) > 32:
            _SCENES.clear()
        _SCENES[key] = sc
    return sc


def _hand_qpos(scene: Scene, q: np.ndarray) -> np.ndarray:
    """(N, M) independent joint angles -> (N, J_all) all hand joints (mimic ones included)."""
    return q @ scene.mimic_matrix.T + scene.mimic_offset


def _set_pose(scene: Scene, d: mujoco.MjData, root: np.ndarray, q_all: np.ndarray):
    m = scene.model
    d.qpos[:] = m.qpos0
    d.qvel[:] = 0.0
    d.qpos[scene.hand_qposadr] = q_all
    d.qpos[scene.obj_qposadr:scene.obj_qposadr + 3] = scene.obj_com
    d.qpos[scene.obj_qposadr + 3:scene.obj_qposadr + 7] = (1.0, 0.0, 0.0, 0.0)
    d.mocap_pos[scene.mocap_id] = root[:3]
    d.mocap_quat[scene.mocap_id] = root[3:7] / np.linalg.norm(root[3:7])


def penetration_depth(scene: Scene, qpos: np.ndarray) -> np.ndarray:
    """(N,) deepest penetration (m, >= 0) between hand geoms and the object's pieces at the
    grasp pose ``qpos`` (N, 7+M), before any simulation."""
    m = scene.model
    d = mujoco.MjData(m)
    q_all = _hand_qpos(scene, qpos[:, 7:])
    hand = np.zeros(m.ngeom, dtype=bool)
    hand[scene.hand_geoms] = True
    objg = np.zeros(m.ngeom, dtype=bool)
    objg[scene.obj_geoms] = True
    out = np.zeros(qpos.shape[0])
    for i in range(qpos.shape[0]):
        _set_pose(scene, d, qpos[i, :7], q_all[i])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_collision(m, d)
        deepest = 0.0
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if (hand[g1] and objg[g2]) or (hand[g2] and objg[g1]):
                deepest = max(deepest, -float(c.dist))
        out[i] = deepest
    return out


def _quat_angle_deg(q: np.ndarray) -> np.ndarray:
    """Rotation angle (deg) of unit quaternions wxyz (..., 4) relative to the identity."""
    w = np.abs(q[..., 0]) / np.maximum(np.linalg.norm(q, axis=-1), 1e-300)
    return np.degrees(2.0 * np.arccos(np.clip(w, 0.0, 1.0)))


def _quat_rel_angle_deg(q: np.ndarray, q0: np.ndarray) -> np.ndarray:
    dot = np.abs(np.sum(q * q0, axis=-1)) / np.maximum(np.linalg.norm(q, axis=-1) * np.linalg.norm(q0, axis=-1), 1e-300)
    return np.degrees(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))


def simulate(scene: Scene, qpos: np.ndarray, pre: np.ndarray, squeeze: np.ndarray, friction: float,
             force: float, cfg: SimConfig, workers: int = 1, record: bool = False) -> Dict[str, np.ndarray]:
    """Run the test sequence for N samples; returns per-sample measures (N,) and, with ``record``,
    the object's trajectory ``pos`` (N, T+1, 3) and ``quat`` (N, T+1, 4) (centre of mass, wxyz; row 0
    the initial state) and ``force`` (T, 3) applied before each step.

    ``qpos``, ``pre``, ``squeeze``: (N, 7+M) grasp, start and PD target; ``force`` in N.
    Measures (p: the centre of mass; g: the end of the grasp phase; 0: the planned pose):
    ``disp_dro`` |p(end) - p(g)| and ``rot_dro`` (deg) over the same interval; ``disp_max`` /
    ``rot_max`` the largest |p(t) - p(g)| / rotation during the pushes; ``disp_total`` the
    largest |p(t) - p(0)| over the whole test; ``grasp_disp`` / ``grasp_rot`` from 0 to g;
    ``finite`` whether the whole run stayed finite (else every measure is inf).
    """
    from mujoco import rollout

    m = scene.model
    set_contact(scene, friction, torsional_length=cfg.torsional_length, solref=cfg.solref, solimp=cfg.solimp)
    N = qpos.shape[0]
    workers = max(1, int(workers))
    datas = [mujoco.MjData(m) for _ in range(workers)]
    d = datas[0]
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    ctrl_spec = (mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED
                 | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
    nstate = mujoco.mj_stateSize(m, full)
    nctrl = mujoco.mj_stateSize(m, ctrl_spec)
    qadr = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME)  # qpos follows time in the state
    oq = qadr + scene.obj_qposadr

    pre_all = _hand_qpos(scene, pre[:, 7:])
    sq_idx = scene.act_joint
    n_grasp = max(1, int(round(cfg.grasp_s / cfg.timestep)))
    n_push = max(1, int(round(cfg.push_s / cfg.timestep)))
    phases = [np.zeros(3)] + [np.asarray(v, dtype=np.float64) * force for v in cfg.directions]
    steps = [n_grasp] + [n_push] * len(cfg.directions)

    init = np.empty((N, nstate))
    ctrl0 = np.empty((N, nctrl))
    for i in range(N):
        _set_pose(scene, d, qpos[i, :7], pre_all[i])
        d.time = 0.0
        d.ctrl[:] = squeeze[i, 7:][sq_idx]
        d.qfrc_applied[:] = 0.0
        mujoco.mj_getState(m, d, init[i], full)
        mujoco.mj_getState(m, d, ctrl0[i], ctrl_spec)
    # where the applied generalised force sits inside a control vector
    d.ctrl[:] = 0.0
    d.qfrc_applied[:] = 0.0
    d.mocap_pos[:] = 0.0
    d.mocap_quat[:] = 0.0
    probe = np.empty(nctrl)
    d.qfrc_applied[scene.obj_dofadr:scene.obj_dofadr + 3] = (1.0, 2.0, 3.0)
    mujoco.mj_getState(m, d, probe, ctrl_spec)
    fidx = [int(np.flatnonzero(probe == k)[0]) for k in (1.0, 2.0, 3.0)]

    p0 = init[:, oq:oq + 3].copy()
    q0 = init[:, oq + 3:oq + 7].copy()
    disp_max = np.zeros(N)  # during the pushes, from the pose at the end of the grasp phase
    rot_max = np.zeros(N)
    disp_total = np.zeros(N)  # over the whole test, from the planned pose
    finite = np.ones(N, dtype=bool)
    p_grasp, q_grasp = p0, q0
    rec_pos, rec_quat = ([p0[:, None]], [q0[:, None]]) if record else (None, None)
    state = init.copy()

    def worst(x):  # per-sample max over steps; non-finite counts as infinitely bad
        return np.max(np.where(np.isfinite(x), x, np.inf), axis=1)

    for ph, (fvec, n) in enumerate(zip(phases, steps)):
        ctrl = ctrl0.copy()
        ctrl[:, fidx] = fvec  # the object's free joint: its first 3 dofs are world-frame forces at the COM
        out = np.empty((N, n, nstate))
        for s in range(0, N, cfg.chunk):
            e = min(N, s + cfg.chunk)
            out_c, _ = rollout.rollout(m, datas if workers > 1 else d, state[s:e], ctrl[s:e, None, :],
                                       control_spec=int(ctrl_spec), nstep=n)
            out[s:e] = out_c
        pos = out[:, :, oq:oq + 3]
        quat = out[:, :, oq + 3:oq + 7]
        finite &= np.isfinite(out).all(axis=(1, 2))
        with np.errstate(invalid="ignore"):
            disp_total = np.fmax(disp_total, worst(np.linalg.norm(pos - p0[:, None], axis=-1)))
            if ph > 0:
                disp_max = np.fmax(disp_max, worst(np.linalg.norm(pos - p_grasp[:, None], axis=-1)))
                rot_max = np.fmax(rot_max, worst(_quat_rel_angle_deg(quat, q_grasp[:, None])))
        state = out[:, -1].copy()
        if ph == 0:
            p_grasp = state[:, oq:oq + 3].copy()
            q_grasp = state[:, oq + 3:oq + 7].copy()
        if record:
            rec_pos.append(pos)
            rec_quat.append(quat)
    p_end = state[:, oq:oq + 3]
    q_end = state[:, oq + 3:oq + 7]
    with np.errstate(invalid="ignore"):
        disp_dro = np.linalg.norm(p_end - p_grasp, axis=-1)
        rot_dro = _quat_rel_angle_deg(q_end, q_grasp)
        grasp_disp = np.linalg.norm(p_grasp - p0, axis=-1)
        grasp_rot = _quat_rel_angle_deg(q_grasp, q0)
    bad = ~finite
    for a in (disp_dro, rot_dro, disp_max, rot_max, disp_total, grasp_disp, grasp_rot):
        a[bad] = np.inf
    res = {"disp_dro": disp_dro, "rot_dro": rot_dro, "disp_max": disp_max, "rot_max": rot_max,
           "disp_total": disp_total, "grasp_disp": grasp_disp, "grasp_rot": grasp_rot, "finite": finite}
    if record:
        res["pos"] = np.concatenate(rec_pos, axis=1)
        res["quat"] = np.concatenate(rec_quat, axis=1)
        res["force"] = np.concatenate([np.repeat(f[None], n, axis=0) for f, n in zip(phases, steps)])
    return res


def _check_qpos(hand_cfg, qpos) -> np.ndarray:
    qpos = np.asarray(qpos, dtype=np.float64)
    M = len(hand_cfg.joint_names)
    if qpos.ndim != 2 or qpos.shape[1] != 7 + M:
        raise ValueError(f"{hand_cfg.name}: qpos must have shape (N, {7 + M}) (root xyz, quat wxyz, {M} joints), "
                         f"got {qpos.shape}")
    if not np.isfinite(qpos).all():
        bad = np.flatnonzero(~np.isfinite(qpos).all(axis=1))
        raise ValueError(f"{hand_cfg.name}: qpos of samples {bad[:8].tolist()} is not finite")
    if np.any(np.linalg.norm(qpos[:, 3:7], axis=1) < 1e-9):
        raise ValueError(f"{hand_cfg.name}: a root quaternion in qpos is zero")
    return qpos


def evaluate(hand_cfg, obj, qpos: np.ndarray, cfg: SimConfig = SimConfig(), workers: int = 1) -> SimResult:
    """Run the disturbance test on grasps ``qpos`` (N, 7+M) of ``obj`` by the hand ``hand_cfg``.

    ``qpos``: root xyz, quaternion wxyz (the base in the object's frame), joints in
    ``hand_cfg.joint_names`` order. The scene is compiled once per (hand, object) and reused.
    """
    t0 = time.perf_counter()
    qpos = _check_qpos(hand_cfg, qpos)
    if int(workers) < 1:
        raise ValueError(f"workers {workers!r}: must be >= 1")
    scene = get_scene(hand_cfg, obj, cfg)
    center = 0.5 * (obj.bounds[0] + obj.bounds[1])
    pre, sq = grasp_controls(hand_cfg, qpos, center, cfg.pregrasp_frac, cfg.squeeze_frac)
    pen = penetration_depth(scene, qpos)
    N = qpos.shape[0]
    runs = {}
    for proto in PROTOCOLS:
        if proto != cfg.protocol and not cfg.run_both:
            continue
        fric, scale = cfg.for_protocol(proto)
        runs[proto] = simulate(scene, qpos, pre, sq, fric, scale * scene.mass, cfg, workers=workers)
    tol_d, tol_r = cfg.max_displacement_m, cfg.max_rotation_deg
    succ = {"dro": np.zeros(N, dtype=bool), "strict": np.zeros(N, dtype=bool)}
    if "dro" in runs:
        r = runs["dro"]
        succ["dro"] = r["finite"] & (r["disp_dro"] <= tol_d)
    if "strict" in runs:
        r = runs["strict"]
        succ["strict"] = r["finite"] & (r["disp_max"] <= tol_d) & (r["rot_max"] <= tol_r) & (pen <= cfg.max_penetration_m)
    r = runs[cfg.protocol]
    disp = r["disp_dro"] if cfg.protocol == "dro" else r["disp_max"]
    rot = r["rot_dro"] if cfg.protocol == "dro" else r["rot_max"]
    details = {f"{p}_{k}": v for p, rr in runs.items() for k, v in rr.items()}
    return SimResult(success=succ[cfg.protocol].copy(), success_dro=succ["dro"], success_strict=succ["strict"],
                     displacement_m=np.asarray(disp, dtype=np.float64), rotation_deg=np.asarray(rot, dtype=np.float64),
                     penetration_m=pen, grasp_displacement_m=np.asarray(r["grasp_disp"], dtype=np.float64),
                     protocol=cfg.protocol, mass_kg=float(scene.mass),
                     seconds=time.perf_counter() - t0, details=details)
