"""Where independent batches run: an ``executor`` is any object with ``map(fn, iterable)`` that
returns the results in input order (``concurrent.futures`` executors, :class:`SerialExecutor`, or
a Dask client adapter). Sweeps, multistart starts and the evolutionary baselines take
``executor=``; tasks are module-level functions with picklable arguments, so any of these can
run them.

Default (``executor=None``): local worker processes, one per core (:func:`local_executor`); a
worker builds the model functions once per structure and keeps them (``codesign.cache``). The
workers end with their parent: on an exception or Ctrl-C in the parent they are terminated, and
on Linux the kernel ends them if the parent is killed (PR_SET_PDEATHSIG).

A Dask cluster (``pip install -e '.[cluster]'``) runs the same tasks: :func:`executor_from`
turns ``--scheduler`` (or ``CODESIGN_SCHEDULER``) into an executor — ``tcp://HOST:PORT`` connects
to a running scheduler, ``local:N`` starts a ``LocalCluster`` of N single-threaded worker
processes, ``serial`` runs in this process. :class:`DaskExecutor` adapts a
``distributed.Client`` to ``map`` (input order) and ``submit``; a Dask worker keeps the compiled
model functions between tasks (``codesign.cache`` lives in the worker process), and a task whose
worker dies is rerun by the scheduler on another. Every task is a pure function of its
arguments, so the figures are the same whichever executor ran them.

Tasks that depend on others (an atlas's warm starts) use ``submit`` and :func:`wait_first`;
:class:`SerialExecutor` and ``concurrent.futures`` executors offer the same.
"""
from __future__ import annotations

import contextlib
import os
import time
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Callable, Iterable, Iterator


class SerialExecutor:
    """Runs every task in this process, in order (for tests, debugging and tiny batches)."""

    def map(self, fn: Callable, *iterables: Iterable) -> Iterator:
        return map(fn, *iterables)

    def submit(self, fn: Callable, *args) -> Future:
        """Run ``fn(*args)`` now; a finished future (its exception kept, as a pool would)."""
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except Exception as exc:              # noqa: BLE001 — delivered by .result()
            fut.set_exception(exc)
        return fut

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


_AMBIENT: list = []     # executors installed by :func:`use` (innermost last)


@contextlib.contextmanager
def use(executor):
    """Within the block, code that takes no ``executor=`` (a study's sweeps, say) runs its
    batches on ``executor`` instead of fresh local processes (None: no change)."""
    if executor is None:
        yield
        return
    _AMBIENT.append(executor)
    try:
        yield
    finally:
        _AMBIENT.pop()


@contextlib.contextmanager
def local_executor(executor=None, workers: int | None = None, tasks: int | None = None):
    """Yield ``executor`` if given (the caller owns it), else the one installed by :func:`use`;
    otherwise a process pool of ``workers`` (default: all cores, at most ``tasks``) that is shut
    down on exit, or a :class:`SerialExecutor` when one worker suffices."""
    if executor is None and _AMBIENT and workers is None:
        executor = _AMBIENT[-1]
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


def executor_workers(executor) -> int | None:
    """How many tasks ``executor`` runs at once, where it says (None: it does not)."""
    if isinstance(executor, SerialExecutor):
        return 1
    return getattr(executor, "workers", None) or getattr(executor, "_max_workers", None)


def wait_first(futures, poll_s: float = 0.05) -> list:
    """Block until at least one of ``futures`` (concurrent.futures or Dask futures) is done;
    the done ones, in the order given. Polls, so that Ctrl-C is seen at once."""
    from . import interrupt
    futures = list(futures)
    while True:
        done = [f for f in futures if f.done()]
        if done or not futures:
            return done
        interrupt.check()
        time.sleep(poll_s)


class DaskExecutor:
    """A ``distributed.Client`` as an executor: ``map`` (results in input order) and ``submit``.
    ``close()`` (or leaving the ``with`` block) closes the client and, if this object started
    it, the local cluster."""

    def __init__(self, client, cluster=None):
        self.client, self.cluster = client, cluster

    @classmethod
    def connect(cls, address: str, timeout_s: float = 10.0) -> "DaskExecutor":
        from distributed import Client
        return cls(Client(address, timeout=timeout_s))

    @classmethod
    def local(cls, workers: int) -> "DaskExecutor":
        """A LocalCluster of ``workers`` single-threaded processes (CasADi and IPOPT are not
        shared between threads), dashboard off."""
        from distributed import Client, LocalCluster
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        return cls(Client(cluster), cluster)

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def submit(self, fn: Callable, *args):
        return self.client.submit(fn, *args, pure=False)

    def map(self, fn: Callable, *iterables: Iterable) -> Iterator:
        futures = self.client.map(fn, *iterables, pure=False)
        return self._results(futures)

    @staticmethod
    def _results(futures) -> Iterator:
        try:
            for f in futures:
                wait_first([f], poll_s=0.02)
                yield f.result()
        finally:
            for f in futures:
                f.cancel()

    def shutdown(self, wait: bool = True) -> None:
        self.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def executor_spec(spec: str | None) -> str | None:
    """The scheduler a run uses: ``spec``, else ``CODESIGN_SCHEDULER``, else None (local
    processes). Checked here, so that a bad one is a one-line error before any work."""
    from .validate import ProblemError
    spec = spec if spec is not None else (os.environ.get("CODESIGN_SCHEDULER") or None)
    if spec is None or spec == "serial":
        return spec
    ok = spec.startswith(("tcp://", "tls://")) or (
        spec.startswith("local:") and spec[6:].isdigit() and 1 <= int(spec[6:]) <= 512)
    if not ok:
        raise ProblemError(f"--scheduler: must be tcp://HOST:PORT (a running Dask scheduler), "
                           f"local:N (N in [1, 512] local Dask workers) or serial, got {spec!r}")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ProblemError(f"--scheduler {spec}: needs Dask; pip install -e '.[cluster]'") \
            from None
    return spec


@contextlib.contextmanager
def executor_from(spec: str | None, workers: int | None = None, tasks: int | None = None):
    """The executor a ``--scheduler`` value names (see :func:`executor_spec`); ``None``: local
    processes (:func:`local_executor`)."""
    from .validate import ProblemError
    spec = executor_spec(spec)
    if spec is None:
        with local_executor(None, workers, tasks) as ex:
            yield ex
        return
    if spec == "serial":
        yield SerialExecutor()
        return
    try:
        ex = DaskExecutor.local(int(spec[6:])) if spec.startswith("local:") else \
            DaskExecutor.connect(spec)
    except (OSError, TimeoutError) as exc:
        raise ProblemError(f"--scheduler {spec}: cannot reach the scheduler ({exc})") from None
    with ex:
        yield ex
