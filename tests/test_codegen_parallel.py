"""derive/codegen/parallel.beside, which runs one generation stage in a forked child beside another:
its value and its exceptions reach the caller as if it had run here, a local function (never pickled)
works, and a block that fails stops the child. Each test says what a failure means."""

from __future__ import annotations

import os
import time

import pytest

from derive.codegen import parallel


def test_the_childs_value_and_process_are_its_own_and_a_local_function_needs_no_pickling():
    """A local closure (unpicklable) runs in another process (its pid differs where the platform forks)
    and its value comes back. A failure means the stage ran in the wrong place or its result was lost."""
    base = 40

    def stage(x):
        return os.getpid(), base + x

    with parallel.beside(stage, 2) as result:
        mine = os.getpid()
        pid, value = result()
    assert value == 42
    assert (pid != mine) == parallel.can_fork()


def test_the_childs_exception_is_raised_by_result():
    """What the child raised is raised in the caller, with its type and message (a failed CasADi save
    must fail the generation's transaction, tests/test_codegen_regeneration.py). A failure means an error
    in the child was swallowed or turned into another."""

    def stage():
        raise ValueError("simulated failure in the child")

    with pytest.raises(ValueError, match="simulated failure in the child"):
        with parallel.beside(stage) as result:
            result()


@pytest.mark.skipif(not parallel.can_fork(), reason="runs the stage first where it cannot fork")
def test_a_failing_block_stops_the_child(tmp_path):
    """An exception in the block leaves it without waiting for the child's work: a 30 s stage is
    stopped, and the file it would write never appears. A failure means a failed generation keeps a
    worker running (and writing) after it returned."""
    marker = tmp_path / "written"

    def stage():
        time.sleep(30)
        marker.write_text("late", encoding="utf-8")

    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match="the block failed"):
        with parallel.beside(stage):
            raise RuntimeError("the block failed")
    assert time.monotonic() - t0 < 10
    time.sleep(0.2)
    assert not marker.exists()
