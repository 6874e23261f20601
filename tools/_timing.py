"""Helpers shared by the timing tools (tools/bench_*.py), which import it as a sibling script."""
import time
from typing import Callable, List, Optional


def mean_seconds(fn: Callable[[], object], repeats: int) -> float:
    """Mean wall seconds of ``fn()`` over ``repeats`` calls, after 3 warm-up calls."""
    for _ in range(3):
        fn()
    t0 = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t0) / repeats


def parse_batches(text: str) -> Optional[List[int]]:
    """'2,8,64' -> [2, 8, 64]; None unless every entry is an integer >= 1 (and there is one)."""
    try:
        batches = [int(b) for b in text.split(",") if b]
    except ValueError:
        return None
    return batches if batches and min(batches) >= 1 else None
