"""Hands: config files, kinematics from URDF or MJCF, batched FK, :class:`HandModel`, the shipped
hands and their checks."""
