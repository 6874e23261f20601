"""Hand descriptions shipped with g4g_torch (installed as ``g4g_torch.robots``).

Each hand lives in ``<name>/`` with an MJCF model and a ``config.yaml`` point-set
description; see ``README.md`` in this folder for the schema.
"""
