"""Compatibility fixes for third-party packages.

pytorch-kinematics (<= 0.10) builds ``JOINT_TYPE_MAP`` in ``pytorch_kinematics.mjcf``
with ``mujoco.mjtJoint`` enum members as keys. With mujoco >= 3.12 ``MjModel.jnt_type``
holds numpy integers, which hash differently from those enums, so
``build_chain_from_mjcf`` raises ``KeyError``. :func:`apply` rebuilds the map with
plain ``int`` keys, which both enum members and numpy integers match.
"""
from __future__ import annotations

import logging

logger = logging.getLogger("g4g_torch")

_APPLIED = False


class _IntKeyMap(dict):
    """A dict whose lookups convert the key with ``int()`` first."""

    def __getitem__(self, key):
        return dict.__getitem__(self, int(key))

    def __contains__(self, key):
        try:
            return dict.__contains__(self, int(key))
        except (TypeError, ValueError):
            return False

    def get(self, key, default=None):
        try:
            return dict.get(self, int(key), default)
        except (TypeError, ValueError):
            return default


def apply() -> bool:
    """Patch ``pytorch_kinematics.mjcf.JOINT_TYPE_MAP``; idempotent.

    Returns True when the patch is in place (False when pytorch-kinematics has no
    MJCF support to patch).
    """
    global _APPLIED
    if _APPLIED:
        return True
    try:
        import pytorch_kinematics.mjcf as pk_mjcf
    except Exception as exc:  # pragma: no cover - optional part of pk
        logger.debug("pytorch_kinematics.mjcf not importable: %s", exc)
        return False
    old = getattr(pk_mjcf, "JOINT_TYPE_MAP", None)
    if old is None:  # pragma: no cover
        return False
    pk_mjcf.JOINT_TYPE_MAP = _IntKeyMap({int(k): v for k, v in old.items()})
    _APPLIED = True
    return True
