"""How a grasp's game ended: the one status enum of the package (no torch import, so that the
data layer can use it cheaply).

The integer of a status is its :class:`Status` value everywhere: the IBR's status tensor
(:func:`g4g_torch.game.ibr.ibr`), the ``status`` tensor of :class:`~g4g_torch.data.dataset.GraspDataset`
and :data:`STATUS_CODES`. Grasp files store the names (``STATUS_NAMES``), not the integers.
"""
from __future__ import annotations

from enum import IntEnum
from typing import Dict, Tuple

__all__ = ["Status", "STATUS_NAMES", "STATUS_CODES", "RUNNING", "status_code"]


class Status(IntEnum):
    CONVERGED = 0  #: |delta| < eps: Player 2 finds no escape (a firm grasp)
    CYCLE = 1  #: delta alternates between two escapes
    STALLED = 2  #: the escape stopped changing
    MAX_ROUNDS = 3  #: T rounds played
    PLAYER1 = 4  #: no game played (the Player1 baseline)
    INFEASIBLE = 5  #: Player 2 found no collision-free start: the grasp penetrates the object

    @property
    def label(self) -> str:
        """The name stored in grasp files, e.g. ``"max_rounds"``."""
        return self.name.lower()


#: the status names, in the order of their codes
STATUS_NAMES: Tuple[str, ...] = tuple(s.label for s in Status)
#: name -> code
STATUS_CODES: Dict[str, int] = {s.label: int(s) for s in Status}
#: the IBR's code of a sample still playing (never stored)
RUNNING = -1


def status_code(name: str) -> int:
    """The code of a status name; ValueError naming it and the known ones otherwise."""
    try:
        return STATUS_CODES[str(name)]
    except KeyError:
        raise ValueError(f"status {name!r}: not one of {', '.join(STATUS_NAMES)}") from None
