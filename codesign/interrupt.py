"""Ctrl-C that stops a run, even inside IPOPT.

CasADi catches any exception raised in a Python callback — a KeyboardInterrupt during a cycle
solve included — and IPOPT then returns as if the problem had failed
(``NonIpopt_Exception_Thrown``), so a plain Ctrl-C let the solve go on to its next stage. The
command line installs :func:`install`: SIGINT then also sets a flag, and :func:`check` — called
between stages and at every trial design — raises KeyboardInterrupt again outside CasADi. The
command exits 130 before writing anything, so the earlier result stays as it was.
"""
from __future__ import annotations

import signal

_FLAG = {"set": False}


def _handler(signum, frame):
    _FLAG["set"] = True
    raise KeyboardInterrupt


def install() -> None:
    """Route SIGINT through the flag (main thread only; a no-op elsewhere)."""
    _FLAG["set"] = False
    try:
        signal.signal(signal.SIGINT, _handler)
    except ValueError:                       # not the main thread
        pass


def check() -> None:
    """Raise KeyboardInterrupt if Ctrl-C was pressed since :func:`install`."""
    if _FLAG["set"]:
        raise KeyboardInterrupt
