"""Where independent batches run: an ``executor`` is any object with ``map(fn, iterable)`` that
returns the results in input order (``concurrent.futures`` executors, :class:`SerialExecutor`, or
a Dask client adapter). Sweeps, multistart starts and the evolutionary baselines take
``executor=``; tasks are module-level functions with picklable arguments, so any of these can
run them.

Default (``executor=None``): local worker processes, one per core (:func:`local_executor`); a
worker builds the model functions once per structure and keeps them (``codesign.cache``). The
workers end with their parent: on an exception or Ctrl-C in the parent they are terminated, and
on Linux the kernel ends them if the parent is killed (PR_SET_PDEATHSIG).
"""
from __future__ import annotations

import contextlib
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Iterable, Iterator


class SerialExecutor:
    """Runs every task in this process, in order (for tests, debugging and tiny batches)."""

    def map(self, fn: Callable, *iterables: Iterable) -> Iterator:
        return map(fn, *iterables)

    def shutdown(self, wait: bool = True) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                   # not on Linux
        return os.cpu_count() or 1


def _die_with_parent() -> None:
    """Worker initializer: on Linux, ask the kernel to end this worker when its parent dies
    (a killed run must not leave its workers running); elsewhere nothing."""
    import signal
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)         # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle


@contextlib.contextmanager
def local_executor(executor=None, workers: int | None = None, tasks: int | None = None):
    """Yield ``executor`` if given (the caller owns it); otherwise a process pool of ``workers``
    (default: all cores, at most ``tasks``) that is shut down on exit, or a
    :class:`SerialExecutor` when one worker suffices."""
    if executor is not None:
        yield executor
        return
    if workers is not None and workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    n = workers or cpu_count()
    if tasks is not None:
        n = max(1, min(n, tasks))
    if n == 1:
        yield SerialExecutor()
        return
    pool = ProcessPoolExecutor(max_workers=n, initializer=_die_with_parent)
    try:
        yield pool
    except BaseException:                     # Ctrl-C or an error: stop the workers now
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)   # no more tasks are sent ...
        for proc in procs:                                # ... and the running ones end
            proc.terminate()
        raise
    pool.shutdown(wait=True)
