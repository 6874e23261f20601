"""Hand configuration files: the paper's point set and the initialisation data.

The schema is documented in ``robots/README.md`` (installed as ``g4g_torch/robots/README.md``).
:func:`load_hand_config` parses and validates a file; every error is a :class:`ConfigError`
whose message names the file, the key and the value.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import yaml

from g4g_torch.hand.kinematics import KinematicTree, ModelError, build_kinematic_tree, load_mj_model

__all__ = [
    "ConfigError", "SphereSpec", "EllipsoidSpec", "ContactSpec", "PalmSpec", "InitSpec",
    "ReferenceSpec", "HandConfig", "load_hand_config",
]

Vec3 = Tuple[float, float, float]
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


class ConfigError(ValueError):
    """A hand configuration that cannot be used. The message names file, key and value."""


@dataclass(frozen=True)
class SphereSpec:
    frame: str  #: frame (body or site) the sphere moves with
    offset: Vec3  #: centre in the frame's coordinates (m)
    radius: float  #: radius r_k (m)


@dataclass(frozen=True)
class EllipsoidSpec:
    frames: Tuple[str, str]  #: frames of the two foci
    offsets: Tuple[Vec3, Vec3]  #: foci in their frames' coordinates (m)
    radius: float  #: semi-minor radius b (m); the semi-major is sqrt(b^2 + c^2)


@dataclass(frozen=True)
class ContactSpec:
    frame: str  #: frame the contact point moves with
    offset: Vec3  #: position in the frame's coordinates (m)
    radius: float  #: contact radius r'_k (m)


@dataclass(frozen=True)
class PalmSpec:
    frame: str  #: frame whose axes are laid on the object's PCA axes
    offset: Vec3  #: palm centre in `frame` coordinates (m)
    axes: Tuple[str, str, str]  #: signed palm axes matched to PCA axes 1, 2, 3
    approach: str  #: signed palm axis that points from the palm towards the object

    def axis_matrix(self):
        """3x3 matrix M whose column i is the palm axis laid on PCA axis i (palm coords)."""
        return [[_signed_axis(a)[r] for a in self.axes] for r in range(3)]

    def approach_vector(self) -> Vec3:
        return _signed_axis(self.approach)


@dataclass(frozen=True)
class InitSpec:
    joints: Dict[str, float] = field(default_factory=dict)  #: initial joint angles (rad)
    rotation_window: Vec3 = (math.pi, math.pi, math.pi)  #: half-widths around the init (rad)
    translation_window: float = 0.05  #: half-width of the base translation window (m)
    standoff: float = 0.0  #: extra palm-to-surface distance along `approach` (m)


@dataclass(frozen=True)
class ReferenceSpec:
    model: str  #: path of the reference model inside the reference folder
    base: Optional[str] = None  #: reference body matching our base
    joints: Dict[str, str] = field(default_factory=dict)  #: our joint name -> reference name


@dataclass
class HandConfig:
    """A validated hand configuration. ``tree`` holds the compiled kinematics."""

    name: str  #: robot name
    path: Path  #: the config file
    model_path: Path  #: the MJCF or URDF file (absolute)
    base: str  #: the body carrying the floating base
    spheres: List[SphereSpec]
    ellipsoids: List[EllipsoidSpec]
    contacts: List[ContactSpec]
    self_collision_exclude: List[Tuple[str, str]]
    palm: Optional[PalmSpec]
    init: InitSpec
    spread_joints: List[str]
    reference: Optional[ReferenceSpec]
    tree: KinematicTree = field(repr=False)
    mj_model: Any = field(repr=False, default=None)
    solver: Dict[str, Any] = field(default_factory=dict)  #: this hand's solver defaults
    #: (:data:`SOLVER_KEYS`), applied by GraspSolver where the GraspSolverCfg leaves them open

    @property
    def joint_names(self) -> List[str]:
        """Independent joints in model order: the layout of every joint-angle tensor."""
        return list(self.tree.actuated)

    @property
    def dof(self) -> int:
        return len(self.tree.actuated)

    @property
    def frames(self) -> List[str]:
        return list(self.tree.frame_body)


def _signed_axis(s: str) -> Vec3:
    s = s.strip().lower()
    sign = -1.0 if s.startswith("-") else 1.0
    v = _AXES[s.lstrip("+-")]
    return tuple(sign * c for c in v)  # type: ignore[return-value]


class _Ctx:
    """Error helper bound to one file."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, value: Any, problem: str) -> ConfigError:
        return ConfigError(f"{self.path}: key '{key}': value {value!r}: {problem}")

    def number(self, key: str, value: Any, *, positive=False, nonneg=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, value, "expected a number")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(key, value, "must be finite")
        if positive and v <= 0:
            raise self.fail(key, value, "must be positive")
        if nonneg and v < 0:
            raise self.fail(key, value, "must not be negative")
        return v

    def vec3(self, key: str, value: Any) -> Vec3:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.fail(key, value, "expected a list of 3 numbers")
        return tuple(self.number(f"{key}[{i}]", v) for i, v in enumerate(value))  # type: ignore

    def string(self, key: str, value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, value, "expected a non-empty string")
        return value

    def mapping(self, key: str, value: Any, allowed: Sequence[str], required: Sequence[str] = ()) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, value, "expected a mapping")
        for k in value:
            if k not in allowed:
                raise self.fail(f"{key}.{k}", value[k], f"unknown key; allowed: {', '.join(allowed)}")
        for k in required:
            if k not in value:
                raise self.fail(f"{key}.{k}", None, "required key is missing")
        return value

    def items(self, key: str, value: Any) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(key, value, "expected a list")
        return value


_TOP_KEYS = ("name", "model", "base", "spheres", "ellipsoids", "contacts", "self_collision", "palm",
             "init", "spread_joints", "reference", "solver")
#: the hand config's ``solver`` keys: p1_inner_iters caps Player 1's L-BFGS iterations per AL
#: step when GraspSolverCfg.p1.inner_iters is None (a positive integer)
SOLVER_KEYS = ("p1_inner_iters",)


def load_hand_config(path) -> HandConfig:
    """Parse, validate and compile a hand configuration file.

    Raises:
        ConfigError: malformed YAML, a missing or unknown key, a missing model file, an
            unknown frame or joint, a negative radius, no contact points, ...
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: config file not found")
    cx = _Ctx(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(f"{path}: malformed YAML{where}: {getattr(exc, 'problem', exc)}") from None
    doc = cx.mapping("(top level)", raw, _TOP_KEYS, required=("name", "model", "contacts"))

    name = cx.string("name", doc["name"])
    model_rel = cx.string("model", doc["model"])
    expanded = os.path.expanduser(os.path.expandvars(model_rel))
    if "$" in expanded:
        raise cx.fail("model", model_rel, "names an environment variable that is not set")
    model_path = (path.parent / expanded).resolve()
    if not model_path.is_file():
        raise cx.fail("model", model_rel, f"model file not found (looked for {model_path.name} beside the config)")
    try:
        mj_model = load_mj_model(model_path)
        base = doc.get("base")
        if base is not None:
            base = cx.string("base", base)
        tree = build_kinematic_tree(mj_model, base, source=str(model_path.name))
    except ModelError as exc:
        msg = str(exc)
        if "base body" in msg and "not found" in msg:
            detail = msg.split("not found", 1)[1].lstrip("; ")
            raise cx.fail("base", doc.get("base"), "no such body in the model"
                          + (f" ({detail})" if detail else "")) from None
        if "base body" in msg:
            raise cx.fail("base", doc.get("base"), msg) from None
        raise ConfigError(f"{path}: key 'model': value {model_rel!r}: {msg}") from None
    frames = tree.frame_body

    def frame(key: str, value: Any) -> str:
        s = cx.string(key, value)
        if s not in frames:
            import difflib

            close = difflib.get_close_matches(s, list(frames), n=3, cutoff=0.4)
            near = ", ".join(sorted(frames)[:12])
            hint = f"closest: {', '.join(close)}; " if close else ""
            raise cx.fail(key, s, f"unknown frame; {hint}the model's frames below the base include: {near} ...")
        return s

    def radius(key: str, value: Any) -> float:
        v = cx.number(key, value)
        if v < 0:
            raise cx.fail(key, value, "radius must not be negative")
        if v == 0:
            raise cx.fail(key, value, "radius must be positive")
        return v

    spheres = []
    for i, it in enumerate(cx.items("spheres", doc.get("spheres"))):
        k = f"spheres[{i}]"
        it = cx.mapping(k, it, ("frame", "offset", "radius"), required=("frame", "radius"))
        spheres.append(SphereSpec(frame(f"{k}.frame", it["frame"]),
                                  cx.vec3(f"{k}.offset", it.get("offset", [0, 0, 0])),
                                  radius(f"{k}.radius", it["radius"])))
    ellipsoids = []
    for i, it in enumerate(cx.items("ellipsoids", doc.get("ellipsoids"))):
        k = f"ellipsoids[{i}]"
        it = cx.mapping(k, it, ("frames", "offsets", "radius"), required=("frames", "radius"))
        fr = it["frames"]
        if not isinstance(fr, list) or len(fr) != 2:
            raise cx.fail(f"{k}.frames", fr, "expected a list of 2 frames")
        offs = it.get("offsets", [[0, 0, 0], [0, 0, 0]])
        if not isinstance(offs, list) or len(offs) != 2:
            raise cx.fail(f"{k}.offsets", offs, "expected a list of 2 offsets")
        e = EllipsoidSpec((frame(f"{k}.frames[0]", fr[0]), frame(f"{k}.frames[1]", fr[1])),
                          (cx.vec3(f"{k}.offsets[0]", offs[0]), cx.vec3(f"{k}.offsets[1]", offs[1])),
                          radius(f"{k}.radius", it["radius"]))
        if e.frames[0] == e.frames[1] and e.offsets[0] == e.offsets[1]:
            raise cx.fail(f"{k}.offsets", offs, "the two foci coincide; use a sphere instead")
        ellipsoids.append(e)
    contacts = []
    craw = doc.get("contacts")
    if not isinstance(craw, list) or not craw:
        raise cx.fail("contacts", craw, "at least one contact point is required")
    for i, it in enumerate(craw):
        k = f"contacts[{i}]"
        it = cx.mapping(k, it, ("frame", "offset", "radius"), required=("frame", "radius"))
        contacts.append(ContactSpec(frame(f"{k}.frame", it["frame"]),
                                    cx.vec3(f"{k}.offset", it.get("offset", [0, 0, 0])),
                                    radius(f"{k}.radius", it["radius"])))
    if not spheres and not ellipsoids:
        raise cx.fail("spheres", doc.get("spheres"), "the point set needs at least one sphere or ellipsoid")

    excl = []
    sc = doc.get("self_collision")
    if sc is not None:
        sc = cx.mapping("self_collision", sc, ("exclude",))
        for i, pair in enumerate(cx.items("self_collision.exclude", sc.get("exclude"))):
            k = f"self_collision.exclude[{i}]"
            if not isinstance(pair, list) or len(pair) != 2:
                raise cx.fail(k, pair, "expected a pair of frames")
            excl.append((frame(f"{k}[0]", pair[0]), frame(f"{k}[1]", pair[1])))

    joints = set(tree.actuated)

    def joint(key: str, value: Any) -> str:
        s = cx.string(key, value)
        if s not in joints:
            if s in tree.joint_names:
                raise cx.fail(key, s, "is a mimic joint, which follows its parent; name the parent")
            import difflib

            close = difflib.get_close_matches(s, list(tree.actuated), n=3, cutoff=0.4)
            hint = f"closest: {', '.join(close)}; " if close else ""
            raise cx.fail(key, s, f"unknown joint; {hint}the joints are: {', '.join(tree.actuated)}")
        return s

    palm = None
    if doc.get("palm") is not None:
        p = cx.mapping("palm", doc["palm"], ("frame", "offset", "axes", "approach"),
                       required=("frame", "axes", "approach"))
        axes = p["axes"]
        if not isinstance(axes, list) or len(axes) != 3 or not all(isinstance(a, str) for a in axes):
            raise cx.fail("palm.axes", axes, "expected 3 signed axis names such as [x, -z, y]")
        for i, a in enumerate(axes):
            if a.strip().lower().lstrip("+-") not in _AXES:
                raise cx.fail(f"palm.axes[{i}]", a, "expected x, y or z with an optional sign")
        if len({a.strip().lower().lstrip("+-") for a in axes}) != 3:
            raise cx.fail("palm.axes", axes, "each of x, y, z must appear once")
        approach = cx.string("palm.approach", p["approach"])
        if approach.strip().lower().lstrip("+-") not in _AXES:
            raise cx.fail("palm.approach", approach, "expected x, y or z with an optional sign")
        palm = PalmSpec(frame("palm.frame", p["frame"]), cx.vec3("palm.offset", p.get("offset", [0, 0, 0])),
                        tuple(axes), approach)  # type: ignore[arg-type]
        import numpy as np

        if np.linalg.det(np.array(palm.axis_matrix())) < 0:
            raise cx.fail("palm.axes", axes, "the axes form a left-handed frame; flip the sign of one")

    init = InitSpec()
    if doc.get("init") is not None:
        it = cx.mapping("init", doc["init"], ("joints", "rotation_window", "translation_window", "standoff"))
        jmap = {}
        jr = it.get("joints") or {}
        if not isinstance(jr, dict):
            raise cx.fail("init.joints", jr, "expected a mapping of joint name to angle")
        lo = dict(zip(tree.actuated, tree.lower))
        hi = dict(zip(tree.actuated, tree.upper))
        for jn, val in jr.items():
            jn = joint(f"init.joints.{jn}", jn)
            v = cx.number(f"init.joints.{jn}", val)
            if not (lo[jn] <= v <= hi[jn]):
                raise cx.fail(f"init.joints.{jn}", val, f"outside the joint's range [{lo[jn]:.4g}, {hi[jn]:.4g}]")
            jmap[jn] = v
        rw = it.get("rotation_window", math.pi)
        if isinstance(rw, (list, tuple)):
            rw = cx.vec3("init.rotation_window", rw)
            for i, v in enumerate(rw):
                if v <= 0:
                    raise cx.fail(f"init.rotation_window[{i}]", v, "must be positive")
        else:
            v = cx.number("init.rotation_window", rw, positive=True)
            rw = (v, v, v)
        init = InitSpec(jmap, rw,
                        cx.number("init.translation_window", it.get("translation_window", 0.05), positive=True),
                        cx.number("init.standoff", it.get("standoff", 0.0)))

    spread = [joint(f"spread_joints[{i}]", j) for i, j in enumerate(cx.items("spread_joints", doc.get("spread_joints")))]

    ref = None
    if doc.get("reference") is not None:
        r = cx.mapping("reference", doc["reference"], ("model", "base", "joints"), required=("model",))
        rj = r.get("joints") or {}
        if not isinstance(rj, dict):
            raise cx.fail("reference.joints", rj, "expected a mapping of our joint name to the reference's")
        for jn in rj:
            joint(f"reference.joints.{jn}", jn)
        ref = ReferenceSpec(cx.string("reference.model", r["model"]),
                            cx.string("reference.base", r["base"]) if r.get("base") is not None else None,
                            {str(k): str(v) for k, v in rj.items()})

    solver = {}
    if doc.get("solver") is not None:
        sv = cx.mapping("solver", doc["solver"], SOLVER_KEYS)
        for k, v in sv.items():
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise cx.fail(f"solver.{k}", v, "expected a positive integer")
            solver[k] = int(v)

    return HandConfig(name=name, path=path.resolve(), model_path=model_path, base=tree.base, spheres=spheres,
                      ellipsoids=ellipsoids, contacts=contacts, self_collision_exclude=excl, palm=palm,
                      init=init, spread_joints=spread, reference=ref, tree=tree, mj_model=mj_model,
                      solver=solver)
