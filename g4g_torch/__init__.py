"""g4g_torch: dexterous grasp synthesis as a two-player game, in PyTorch.

The package's layers, each importing only from those below it:

- :mod:`g4g_torch.cli`      the ``g4g`` command line, one module per subcommand
- :mod:`g4g_torch.data`     the grasp-file schema, training-data generation, :class:`GraspDataset`
- :mod:`g4g_torch.viz`      drawings and TensorBoard logging
- :mod:`g4g_torch.sim`      the MuJoCo disturbance test (scene, controller, evaluation)
- :mod:`g4g_torch.solver`   :class:`GraspSolver`, its config and result, the firm-grasp certificate
- :mod:`g4g_torch.game`     the paper's terms (psi, phi, phi_self, J), the players, the AL, IBR, init
- :mod:`g4g_torch.optim`    the batched per-sample L-BFGS
- :mod:`g4g_torch.objects`  :class:`ObjectModel` and the built-in objects
- :mod:`g4g_torch.hand`     hand configs, kinematics, batched FK, :class:`HandModel`, the shipped hands
- :mod:`g4g_torch.util`     se(3), files, the allocator

``import g4g_torch`` is cheap: the names below are imported on first use.
"""

__version__ = "0.1.0"

import importlib as _importlib
import logging as _logging

_logging.getLogger("g4g_torch").addHandler(_logging.NullHandler())

#: public name -> module that defines it (imported on first access)
_LAZY = {
    "GraspSolver": "g4g_torch.solver",
    "GraspSolverCfg": "g4g_torch.solver",
    "IBRCfg": "g4g_torch.solver",
    "ALCfg": "g4g_torch.solver",
    "Player1Cfg": "g4g_torch.solver",
    "Player2Cfg": "g4g_torch.solver",
    "GraspResult": "g4g_torch.solver",
    "certify": "g4g_torch.solver",
    "HandModel": "g4g_torch.hand.model",
    "load_hand_config": "g4g_torch.hand.config",
    "list_robots": "g4g_torch.hand.registry",
    "ObjectModel": "g4g_torch.objects",
    "load_object": "g4g_torch.objects",
    "BUILTIN_OBJECTS": "g4g_torch.objects",
    "GraspDataset": "g4g_torch.data.dataset",
    "load_grasps": "g4g_torch.data.schema",
    "save_grasps": "g4g_torch.data.schema",
    "SimConfig": "g4g_torch.sim.evaluate",
    "evaluate": "g4g_torch.sim.evaluate",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name):
    mod = _LAZY.get(name)
    if mod is None:
        try:  # a subpackage, e.g. g4g_torch.solver
            return _importlib.import_module(f"g4g_torch.{name}")
        except ModuleNotFoundError:
            raise AttributeError(f"module 'g4g_torch' has no attribute {name!r}") from None
    value = getattr(_importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
