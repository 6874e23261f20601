"""``--solver KEY=VALUE`` options: parsed and checked once, for the ``g4g`` command line and the
scripts of ``experiments/`` and ``tools/``.

    from g4g_torch.solver.options import parse_options, solver_cfg
    opts = parse_options(["tune_malloc=false", "ibr.T=5"], "--solver")  # {"tune_malloc": False, "ibr.T": 5}
    cfg = solver_cfg(opts, "--solver", method="player1")                # a GraspSolverCfg

A key is a top-level field of :class:`~g4g_torch.solver.config.GraspSolverCfg` (``dtype``,
``num_points``) or, dotted, a field of one of its groups (``ibr.T``, ``al.inner_solver``,
``p1.rescue_scale``, ``p2.starts``). Values are JSON where they parse as JSON (``true``, ``5``,
``1e-3``, ``null``), else the string itself (``dtype=float64``). :func:`solver_cfg` checks every
key against the fields and every value against the field's type annotation (read from the
dataclasses, so fields added or removed there need no change here), and names the key and value
of the first it refuses; a key of the former flat config (``T``, ``W1``, ``p1_rescue_scale``)
is refused with its new dotted key (:data:`RENAMED`).
"""
from __future__ import annotations

import dataclasses
import json
import operator
import typing
from typing import Dict, Iterable, List, Optional

__all__ = ["parse_options", "solver_cfg", "check_value", "option_keys", "as_options", "renamed", "flat_keys",
           "RENAMED"]

#: the keys of the former flat GraspSolverCfg -> their dotted keys now
RENAMED = {
    "T": "ibr.T", "ibr_eps": "ibr.eps", "ibr_eps_prime": "ibr.eps_prime",
    "rho0": "al.rho0", "rho_factor": "al.rho_factor", "rho_max": "al.rho_max",
    "rel_improvement": "al.rel_improvement", "inner_iters": "al.inner_iters", "inner_solver": "al.inner_solver",
    "screen_margin": "al.screen_margin",
    "W1": "p1.W", "C_tol": "p1.C_tol", "p1_inner_iters": "p1.inner_iters", "p1_min_outer": "p1.min_outer",
    "p1_escape_points": "p1.escape_points", "p1_escape_margin": "p1.escape_margin",
    "p1_rescue_scale": "p1.rescue_scale",
    "W2": "p2.W", "phi_tol": "p2.phi_tol", "p2_min_outer": "p2.min_outer", "p2_starts": "p2.starts",
    "eps_rotation": "p2.eps_rotation", "eps_translation": "p2.eps_translation",
}


def renamed(key: str) -> Optional[str]:
    """The dotted key that replaced ``key`` of the former flat GraspSolverCfg, or None."""
    return RENAMED.get(key)


def flat_keys(solver) -> str:
    """"" for a stored solver dict (``asdict`` of a GraspSolverCfg) of this version; for one of
    the former flat config, its first flat keys and their new names, for an error message:
    ``"T, W1, W2, ...; now ibr.T, p1.W, p2.W, ..."``."""
    flat = sorted(k for k in solver if k in RENAMED) if isinstance(solver, dict) else []
    if not flat:
        return ""
    return f"{', '.join(flat[:3])}, ...; now {', '.join(RENAMED[k] for k in flat[:3])}, ..."


def parse_options(items: Optional[Iterable[str]], flag: str = "--solver") -> Dict[str, object]:
    """``KEY=VALUE`` strings to a dict (values parsed as JSON where they are, else kept as strings).

    ValueError, naming ``flag`` and the item, for an item without ``=``, an empty key or a key
    given twice."""
    out: Dict[str, object] = {}
    for it in items or []:
        if not isinstance(it, str) or "=" not in it:
            raise ValueError(f"{flag} {it!r}: expected KEY=VALUE")
        k, v = it.split("=", 1)
        k = k.strip()
        if not k:
            raise ValueError(f"{flag} {it!r}: the key before '=' is empty")
        if k in out:
            raise ValueError(f"{flag} {k}: given twice ({k}={out[k]!r} and {it!r})")
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def _describe(tp) -> str:
    if tp is type(None):
        return "null"
    origin = typing.get_origin(tp)
    if origin is typing.Union:
        return " or ".join(_describe(a) for a in typing.get_args(tp))
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    return names.get(tp, getattr(tp, "__name__", str(tp)))


_MISMATCH = object()


def _coerce(value, tp):
    """``value`` as type ``tp`` (ints accepted for floats), or _MISMATCH."""
    if tp is typing.Any:
        return value
    if tp is type(None):
        return None if value is None else _MISMATCH
    origin = typing.get_origin(tp)
    if origin is typing.Union:
        for a in typing.get_args(tp):
            v = _coerce(value, a)
            if v is not _MISMATCH:
                return v
        return _MISMATCH
    if tp is bool:
        return value if isinstance(value, bool) else _MISMATCH
    if tp is int:
        return value if isinstance(value, int) and not isinstance(value, bool) else _MISMATCH
    if tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return float(value) if ok else _MISMATCH
    if tp is str:
        return value if isinstance(value, str) else _MISMATCH
    if isinstance(tp, type):
        return value if isinstance(value, tp) else _MISMATCH
    return value  # an annotation this check does not know: left to the dataclass


def _annotation(cls, key: str):
    """The type annotation of field ``key`` of dataclass ``cls`` (dotted: a field of a nested
    dataclass field), or typing.Any where there is none."""
    *groups, name = key.split(".")
    for g in groups:
        cls = typing.get_type_hints(cls).get(g)
        if not dataclasses.is_dataclass(cls):
            return typing.Any
    return typing.get_type_hints(cls).get(name, typing.Any)


def check_value(cls, key: str, value, flag: str = "--solver"):
    """``value`` checked (and converted: int -> float) against the annotation of
    field ``key`` (dotted for a nested dataclass's field: ``p1.W``) of dataclass ``cls``;
    ValueError naming ``flag``, the key and the value."""
    tp = _annotation(cls, key)
    v = _coerce(value, tp)
    if v is _MISMATCH:
        raise ValueError(f"{flag} {key}={value!r}: {key} must be {_describe(tp)}, "
                         f"got {type(value).__name__} {value!r}")
    return v


def option_keys(cls=None, prefix: str = "") -> List[str]:
    """The keys :func:`solver_cfg` sets, in field order: each field of ``cls`` (default
    GraspSolverCfg), and for a field that is itself a dataclass its fields, dotted."""
    if cls is None:
        from g4g_torch.solver.config import GraspSolverCfg as cls
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if dataclasses.is_dataclass(hints.get(f.name)):
            out += option_keys(hints[f.name], f"{prefix}{f.name}.")
        else:
            out.append(prefix + f.name)
    return out


def as_options(cfg) -> Dict[str, object]:
    """{key: value} of every :func:`option_keys` key of ``cfg`` (a GraspSolverCfg):
    ``solver_cfg(as_options(cfg))`` is ``cfg`` again."""
    return {k: operator.attrgetter(k)(cfg) for k in option_keys(type(cfg))}


def solver_cfg(options: Optional[Dict[str, object]] = None, flag: str = "--solver", **fixed):
    """A :class:`~g4g_torch.solver.GraspSolverCfg` from ``options`` (e.g. :func:`parse_options`'s
    dict) and the caller's ``fixed`` fields (those its own flags set, e.g. ``method``, or dotted:
    ``**{"ibr.T": 5}``).

    Refused, with a ValueError naming ``flag``, the key and the value: a key that is no field of
    GraspSolverCfg (a key of the former flat config names its new dotted key), a key among
    ``fixed`` (its own flag sets it), a value of the wrong type for the field's annotation, and a
    value the config itself rejects."""
    from g4g_torch.solver.config import GraspSolverCfg

    options = dict(options or {})
    names = option_keys(GraspSolverCfg)
    groups = {k.split(".", 1)[0]: k for k in reversed(names) if "." in k}  # group -> its first key
    settable = [k for k in names if k not in fixed]
    kw = {}
    for k, v in options.items():
        if k in fixed:
            raise ValueError(f"{flag} {k}={v!r}: {k!r} is set by its own option here (to {fixed[k]!r}); "
                             f"give it there")
        if k not in names:
            if renamed(k):
                raise ValueError(f"{flag} {k}: now {renamed(k)} (the solver config is nested; give "
                                 f"{renamed(k)}={json.dumps(v, default=str)})")
            if k in groups:
                raise ValueError(f"{flag} {k}={v!r}: {k!r} is a group of fields: set each by its dotted key, "
                                 f"e.g. {groups[k]}")
            raise ValueError(f"{flag} {k}={v!r}: {k!r} is not a GraspSolverCfg field to set here; "
                             f"fields: {', '.join(settable)}")
        kw[k] = check_value(GraspSolverCfg, k, v, flag)
    bad_fixed = [k for k in fixed if k not in names]
    if bad_fixed:  # a caller's mistake (or a field that was removed), not the user's
        raise ValueError(f"{bad_fixed[0]!r} is not a GraspSolverCfg field"
                         + (f": now {renamed(bad_fixed[0])!r}" if renamed(bad_fixed[0]) else ""))
    try:
        return GraspSolverCfg().replace(**fixed, **kw)
    except (TypeError, ValueError) as e:  # a value the config's own checks refuse (e.g. ibr.T=0)
        if not kw:
            raise
        given = " ".join(f"{k}={v!r}" for k, v in options.items())
        raise ValueError(f"{flag} {given}: {e}") from None
