import platform
import sys

import pytest

from g4g_torch.util import runtime
from g4g_torch.solver import GraspSolver, GraspSolverCfg

glibc = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"


@pytest.mark.skipif(not glibc, reason="mallopt is glibc's")
def test_tune_malloc_applies_on_glibc():
    assert runtime.tune_malloc() is True
    assert runtime.malloc_tuned()


def test_tune_malloc_rejects_a_threshold_that_is_no_c_int():
    with pytest.raises(ValueError, match="mmap_threshold"):
        runtime.tune_malloc(mmap_threshold=1 << 40)
    with pytest.raises(ValueError, match="trim_threshold"):
        runtime.tune_malloc(trim_threshold=0)


def test_solver_cfg_can_leave_the_allocator_alone(monkeypatch):
    calls = []
    monkeypatch.setattr("g4g_torch.solver.solver.tune_malloc", lambda: calls.append(1))
    GraspSolver("barrett", GraspSolverCfg(tune_malloc=False))
    assert calls == []
    GraspSolver("barrett", GraspSolverCfg())
    assert calls == [1]
