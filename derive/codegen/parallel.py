"""Two independent stages of one generation on two cores: one in a forked worker, one here.

Generation is single-threaded SymPy and printing; a few of its stages do not depend on each other (the
two builds' CSE, the CasADi save beside the C printing). Where the platform forks and the machine has a
second core, ``beside`` runs one of them in a forked child while the caller runs the other; elsewhere
it runs it first. Either way the result is the same: the child sees the parent's state as of the fork
(the function and its arguments are inherited, never pickled) and sends back its result, or what it
raised, pickled.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any


def can_fork() -> bool:
    return (os.cpu_count() or 1) > 1 and "fork" in mp.get_all_start_methods()


@contextmanager
def beside(fn: Callable[..., Any], *args) -> Iterator[Callable[[], Any]]:
    """``with beside(f, x) as result: ...; y = result()``: f(x) runs in a forked child while the block
    runs; result() waits for it and returns its value or raises what it raised. Leaving the block
    without asking for the result (an exception in it) stops the child."""
    if not can_fork():
        value = fn(*args)
        yield lambda: value
        return
    fork = mp.get_context("fork")
    receive, send = fork.Pipe(duplex=False)
    child = fork.Process(target=_run, args=(send, fn, args), daemon=True)
    child.start()
    send.close()
    got: list = []

    def result():
        if not got:
            try:
                got.append(receive.recv())
            except EOFError:
                got.append(
                    ("error", RuntimeError(f"{fn.__name__}: the worker exited ({child.exitcode}) with no result"))
                )
        kind, value = got[0]
        if kind == "error":
            raise value
        return value

    try:
        yield result
    finally:
        if not got:
            child.terminate()
        child.join()
        receive.close()


def _run(send, fn: Callable[..., Any], args: tuple) -> None:
    """The child: fn(*args) sent back as ("ok", value) or ("error", exception)."""
    try:
        out: tuple = ("ok", fn(*args))
    except BaseException as exc:  # noqa: BLE001 (re-raised in the parent)
        out = ("error", exc)
    try:
        send.send(out)
    except Exception as exc:  # a value or an exception that does not pickle
        send.send(("error", RuntimeError(f"{fn.__name__}: {out[1]!r} could not be sent back ({exc})")))
    finally:
        send.close()
