"""Compile CasADi functions to native code, with an on-disk cache.

CasADi's SX virtual machine evaluates our step functions correctly but ~10× slower than the C
that CasADi generates for them. :func:`compiled` generates C for a function, compiles it with the
system C compiler (``$CC``, default ``gcc``) into a shared library cached under
``$CODESIGN_CACHE`` (default ``~/.cache/codesign``) by the SHA-256 of the source, and loads it
with ``casadi.external``. The compiled function computes the same numbers as the interpreted one
(same expression graph; tested).

If no compiler is available, or ``CODESIGN_JIT=0``, the interpreted function is returned and a
single warning says so: results are the same, only slower.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

_WARNED = False


def cache_dir() -> Path:
    return Path(os.environ.get("CODESIGN_CACHE", Path.home() / ".cache" / "codesign"))


def jit_enabled() -> bool:
    return os.environ.get("CODESIGN_JIT", "1") not in ("0", "false", "no")


def compiled(fun: ca.Function) -> ca.Function:
    """Native-code version of ``fun`` (or ``fun`` itself when compilation is unavailable)."""
    global _WARNED
    cc = os.environ.get("CC", "gcc")
    if not jit_enabled() or shutil.which(cc) is None:
        if not _WARNED and jit_enabled():
            warnings.warn(f"codesign: no C compiler ({cc!r}) found; using CasADi's interpreter "
                          f"(same results, ~10x slower)", RuntimeWarning, stacklevel=2)
            _WARNED = True
        return fun
    name = fun.name()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.c"
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        code = src.read_bytes()
        digest = hashlib.sha256(code + ca.__version__.encode()).hexdigest()[:20]
        lib = cache_dir() / f"{name}_{digest}.so"
        if not lib.exists():
            lib.parent.mkdir(parents=True, exist_ok=True)
            part = lib.with_suffix(f".{os.getpid()}.part")
            proc = subprocess.run([cc, "-O1", "-fPIC", "-shared", str(src), "-o", str(part),
                                   "-lm"], capture_output=True, text=True)
            if proc.returncode != 0:
                part.unlink(missing_ok=True)
                if not _WARNED:
                    warnings.warn(f"codesign: compiling {name} failed ({proc.stderr[-300:]}); "
                                  f"using CasADi's interpreter", RuntimeWarning, stacklevel=2)
                    _WARNED = True
                return fun
            os.replace(part, lib)             # atomic: concurrent processes never see half a file
    return ca.external(name, str(lib))
