"""Tests of jibcrane_core.book.executor: the in-process loop and thread pool keep the order."""

import threading
import time

import pytest

from jibcrane_core.book.executor import run_tasks


def _slow_square(x):
    time.sleep(0.01 * (5 - x))  # later calls finish first
    return x * x, threading.get_ident()


@pytest.mark.parametrize("threads", [1, 2, 4])
def test_results_keep_the_order_of_the_arguments(threads):
    seen = []
    out = run_tasks(_slow_square, [(x,) for x in range(5)], threads=threads,
                    on_result=lambda i, r: seen.append(i))
    assert [r[0] for r in out] == [0, 1, 4, 9, 16]
    assert sorted(seen) == list(range(5))
    used = {r[1] for r in out}
    assert (len(used) == 1) if threads == 1 else (len(used) > 1)


def _fails_on_three(x):
    if x == 3:
        raise ValueError("x=3 refused")
    return x


@pytest.mark.parametrize("threads", [1, 2])
def test_a_failed_call_propagates(threads):
    with pytest.raises(ValueError, match="x=3 refused"):
        run_tasks(_fails_on_three, [(x,) for x in range(6)], threads=threads)
