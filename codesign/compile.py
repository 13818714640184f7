"""Compile CasADi functions to native code, with an on-disk cache.

CasADi's SX virtual machine evaluates our step functions correctly but ~10× slower than the C
that CasADi generates for them. :func:`native` generates C for a function, compiles it with the
system C compiler (``$CC``, default ``gcc``) into a shared library cached under
``$CODESIGN_CACHE`` (default ``~/.cache/codesign``) by the SHA-256 of the source and flags, and
calls the compiled C entry point directly through ``ctypes`` with numpy buffers. The compiled
function computes the same numbers as the interpreted one (same expression graph; tested).

:func:`native_map` compiles a step function once for every grid: its C and a loop over the
steps whose count is an argument (CasADi's own map writes the count into its C, so each grid
compiled its own copy; the same bits either way, tested).

If no compiler is available, or ``CODESIGN_JIT=0``, the interpreter runs behind the same
interface and a single warning says so: results are the same, only slower.

Why ctypes: Converting CasADi DM
results to numpy goes element by element (``DM.full``; a profile of the 8-variable solve: 3.7 of
11.9 s), and each input is copied into a DM; here inputs are read and outputs written in place,
column-major, with no conversion. Every input and output must be dense.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

_WARNED = False
CFLAGS = tuple(os.environ.get("CODESIGN_CFLAGS", "-O1").split()) + ("-fPIC", "-shared")


def cache_dir() -> Path:
    return Path(os.environ.get("CODESIGN_CACHE", Path.home() / ".cache" / "codesign"))


def jit_enabled() -> bool:
    return os.environ.get("CODESIGN_JIT", "1") not in ("0", "false", "no")


def native(fun: ca.Function):
    """A callable ``f(*arrays) -> [numpy arrays]`` evaluating ``fun`` in compiled code with no
    DM conversions (:class:`NativeFunction`), or the interpreter behind the same interface.
    ``CODESIGN_NATIVE=0`` calls the compiled code through CasADi instead (DM in, DM out: the
    first version's path, kept as the benchmarks' baseline)."""
    lib = _library(fun)
    if lib is None:
        return _Interpreted(fun)
    if os.environ.get("CODESIGN_NATIVE", "1") in ("0", "false", "no"):
        return _Interpreted(ca.external(fun.name(), str(lib)))
    return NativeFunction(fun, lib)


def native_map(fun: ca.Function, n: int, variant=None):
    """``native(fun.map(n))``, the same numbers, from a library that does not depend on n: the
    C of ``fun`` and a loop over the n steps (:data:`_MAP_LOOP`) whose count is an argument.
    CasADi's own map writes n into its C, so every grid compiled its own copy of each step
    function (the Hessian blocks: ~12 s each; a fresh test run compiled 20 of them).

    ``variant``: a callable building the same function for another grid, when the grid enters
    ``fun`` as constants (the Hessian blocks' 1/N and N). The lines where the two C sources
    differ must each assign one literal (else the library is compiled for this grid alone);
    they read the values of ``fun``'s own literals at run time instead, so one library serves
    every grid with the bits of each grid's own C. Which library and which values a grid's C
    maps to is remembered next to the libraries, so the variant is built only once."""
    if _compiler() is None:
        return _Interpreted(fun.map(n))
    code, consts = _c_source(fun), np.zeros(0)
    if variant is not None:
        known = _read_index(fun, code)
        if known == "per grid":
            return native(fun.map(n))
        if known is not None:
            lib, consts = known
            return _map_function(fun, n, lib, consts)
        shared = _grid_constants(code, _c_source(variant()))
        if shared is None:                    # the grid is not only constants: its own library
            _write_index(fun, code, None, ())
            return native(fun.map(n))
        shared_code, consts = shared
        lib = _library(fun, source=shared_code, map_loop=True, n_consts=len(consts))
        if lib is not None:
            _write_index(fun, code, lib, consts)
        return _map_function(fun, n, lib, consts)
    return _map_function(fun, n, _library(fun, source=code, map_loop=True), consts)


def _map_function(fun, n, lib, consts):
    if lib is None:
        return _Interpreted(fun.map(n))
    if os.environ.get("CODESIGN_NATIVE", "1") in ("0", "false", "no"):   # the baseline path
        return native(fun.map(n)) if len(consts) else \
            _Interpreted(ca.external(fun.name(), str(lib)).map(n))
    return NativeFunction(fun, lib, n_map=n, consts=consts)


def _index_path(fun, code: str) -> Path:
    return cache_dir() / f"map_{fun.name()}_{_digest(code.encode())}.json"


def _read_index(fun, code: str):
    """(library, grid constants) remembered for this C of ``fun``, or None."""
    import json
    try:
        entry = json.loads(_index_path(fun, code).read_text())
        if entry["library"] is None:
            return "per grid"
        lib = cache_dir() / entry["library"]
        return (lib, np.array(entry["constants"], float)) if lib.exists() else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write_index(fun, code: str, lib: Path | None, consts) -> None:
    """Remember which library (None: one per grid) and constants this C of ``fun`` maps to."""
    import json
    path = _index_path(fun, code)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_suffix(f".{os.getpid()}.part")
    # repr of a float round-trips: the same doubles as the C's literals
    part.write_text(json.dumps({"library": None if lib is None else lib.name,
                                "constants": [float(c) for c in consts]}))
    os.replace(part, path)


_LITERAL = re.compile(r"^(\s*)(a\d+)=([-+]?[0-9.]+(?:e[-+]?[0-9]+)?);$")


def _grid_constants(code: str, other: str):
    """(``code`` with each line where it differs from ``other`` reading ``codesign_k[j]``, the
    values of those lines' literals in ``code``), or None if a differing line is not one
    literal assigned to the same work variable in both."""
    a, b = code.split("\n"), other.split("\n")
    if len(a) != len(b):
        return None
    values = []
    for i, (x, y) in enumerate(zip(a, b)):
        if x == y:
            continue
        mx, my = _LITERAL.match(x), _LITERAL.match(y)
        if not (mx and my and mx.group(2) == my.group(2)):
            return None
        a[i] = f"{mx.group(1)}{mx.group(2)}=codesign_k[{len(values)}];"
        values.append(float(mx.group(3)))       # 17 significant digits: the same double
    return "\n".join(a), np.array(values)


# Step k of a map reads and writes the k-th block of every (dense, column-major) argument,
# as CasADi's serial map does; the step function is called with the same work arrays each time.
# ``k`` holds the grid's constants (:func:`_grid_constants`), copied where the step reads them.
_MAP_LOOP = """
CASADI_SYMBOL_EXPORT int {name}_map(const casadi_real** arg, casadi_real** res,
                                    casadi_int* iw, casadi_real* w, int n, const double* k) {{
  static const casadi_int nnz_in[{n_in}] = {{{nnz_in}}};
  static const casadi_int nnz_out[{n_out}] = {{{nnz_out}}};
  const casadi_real* a[{n_arg}];
  casadi_real* r[{n_res}];
  int s, i;
  for (i = 0; i < {n_consts}; ++i) codesign_k[i] = k[i];
  for (i = 0; i < {n_arg}; ++i) a[i] = 0;
  for (i = 0; i < {n_res}; ++i) r[i] = 0;
  for (s = 0; s < n; ++s) {{
    for (i = 0; i < {n_in}; ++i) a[i] = arg[i] + s * nnz_in[i];
    for (i = 0; i < {n_out}; ++i) r[i] = res[i] + s * nnz_out[i];
    if ({name}(a, r, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


class _Interpreted:
    """The fallback: the same call signature over CasADi's interpreter."""

    def __init__(self, fun: ca.Function):
        self.fun = fun

    def __call__(self, *args):
        return [np.asarray(r.full()) for r in self.fun(*args)] if self.fun.n_out() > 1 else \
            [np.asarray(self.fun(*args).full())]


class NativeFunction:
    """The C entry point of a compiled CasADi function, called with numpy buffers.

    ``name(const double** arg, double** res, casadi_int* iw, double* w, int mem)`` with the
    work sizes of ``name_work``; outputs come back as fresh (n, m) float arrays (column-major
    data, as CasADi stores a dense matrix)."""

    def __init__(self, fun: ca.Function, lib: Path, n_map: int | None = None, consts=None):
        for i in range(fun.n_in()):
            if not fun.sparsity_in(i).is_dense():
                raise ValueError(f"native: input {fun.name_in(i)} of {fun.name()} is sparse")
        for i in range(fun.n_out()):
            if not fun.sparsity_out(i).is_dense():
                raise ValueError(f"native: output {fun.name_out(i)} of {fun.name()} is sparse")
        self.name = fun.name()
        self._lib = ctypes.CDLL(str(lib))
        int_t = {4: ctypes.c_int32, 8: ctypes.c_int64}[
            getattr(self._lib, f"{self.name}_casadi_int_size")()]
        sz = [int_t() for _ in range(4)]
        work = getattr(self._lib, f"{self.name}_work")
        work(*[ctypes.byref(v) for v in sz])
        n_arg, n_res, n_iw, n_w = (max(int(v.value), 1) for v in sz)
        k = 1 if n_map is None else int(n_map)      # a map over k steps: k blocks of columns
        self.in_shapes = [(fun.size1_in(i), k * fun.size2_in(i)) for i in range(fun.n_in())]
        self.out_shapes = [(fun.size1_out(i), k * fun.size2_out(i)) for i in range(fun.n_out())]
        self._arg = (ctypes.c_void_p * max(n_arg, len(self.in_shapes)))()
        self._res = (ctypes.c_void_p * max(n_res, len(self.out_shapes)))()
        self._iw = np.zeros(n_iw, dtype=np.int64 if int_t is ctypes.c_int64 else np.int32)
        self._w = np.zeros(n_w)
        self._f = getattr(self._lib, self.name if n_map is None else f"{self.name}_map")
        self._f.restype = ctypes.c_int
        self._f.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int] + (
            [] if n_map is None else [ctypes.c_void_p])
        self._last = 0 if n_map is None else k      # mem 0, or the map's step count
        self._k = np.ascontiguousarray(np.r_[np.asarray(consts if consts is not None else
                                                        [], float), 0.0])
        self._extra = () if n_map is None else (self._k.ctypes.data,)

    def __call__(self, *args):
        if len(args) != len(self.in_shapes):
            raise TypeError(f"{self.name}: {len(self.in_shapes)} inputs, got {len(args)}")
        keep = []
        for i, (a, shape) in enumerate(zip(args, self.in_shapes)):
            a = np.asarray(a, dtype=float)
            if a.size != shape[0] * shape[1] and a.size in (1, shape[0]):   # CasADi's repmat
                a = np.tile(a.reshape(-1, 1), (shape[0] // a.size, shape[1]))
            if a.size != shape[0] * shape[1]:
                raise ValueError(f"{self.name}: input {i} must have {shape[0]}x{shape[1]} "
                                 f"values, got shape {a.shape}")
            a = np.ascontiguousarray(a.reshape(shape).T) if a.ndim == 2 else \
                np.ascontiguousarray(a.ravel())
            keep.append(a)
            self._arg[i] = a.ctypes.data
        outs = [np.empty((m, n)) for n, m in self.out_shapes]      # transposed: column-major
        for i, o in enumerate(outs):
            self._res[i] = o.ctypes.data
        if self._f(self._arg, self._res, self._iw.ctypes.data, self._w.ctypes.data, self._last,
                   *self._extra):
            raise RuntimeError(f"{self.name}: the compiled function reported an error")
        return [o.T for o in outs]


_NOTICED = False


def _notice_once() -> None:
    """Say once per process that the model is being compiled (the first run takes ~10 s more;
    later runs load the cached libraries)."""
    global _NOTICED
    if not _NOTICED:
        _NOTICED = True
        print(f"codesign: compiling the model functions to C (first run only; cached in "
              f"{cache_dir()})", file=sys.stderr, flush=True)


def _compiler() -> str | None:
    """The C compiler to use, or None (``CODESIGN_JIT=0``, or none found: said once)."""
    global _WARNED
    cc = os.environ.get("CC", "gcc")
    if jit_enabled() and shutil.which(cc) is not None:
        return cc
    if not _WARNED and jit_enabled():
        warnings.warn(f"codesign: no C compiler ({cc!r}) found; using CasADi's interpreter "
                      f"(same results, ~10x slower)", RuntimeWarning, stacklevel=3)
        _WARNED = True
    return None


def _digest(code: bytes) -> str:
    """The cache key of a C source: its text, CasADi's version and the compiler flags."""
    return hashlib.sha256(code + ca.__version__.encode() + " ".join(CFLAGS).encode()
                          ).hexdigest()[:20]


def _c_source(fun: ca.Function) -> str:
    """CasADi's generated C of ``fun`` (no header)."""
    name = fun.name()
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        return (Path(tmp) / f"{name}.c").read_text()


def _library(fun: ca.Function, source: str | None = None, map_loop: bool = False,
             n_consts: int = 0) -> Path | None:
    """The shared library of ``fun``'s generated C, or of ``source`` (built and cached on first
    use), or None; with ``map_loop``, also its n-step loop ``<name>_map`` (:func:`native_map`),
    reading ``n_consts`` grid constants."""
    global _WARNED
    cc = _compiler()
    if cc is None:
        return None
    name = fun.name()
    text = source if source is not None else _c_source(fun)
    if map_loop:
        text = (f"static double codesign_k[{max(n_consts, 1)}];\n" + text + _MAP_LOOP.format(
            name=name, n_in=fun.n_in(), n_out=fun.n_out(), n_consts=n_consts,
            n_arg=max(fun.sz_arg(), fun.n_in()), n_res=max(fun.sz_res(), fun.n_out()),
            nnz_in=", ".join(str(fun.nnz_in(i)) for i in range(fun.n_in())),
            nnz_out=", ".join(str(fun.nnz_out(i)) for i in range(fun.n_out()))))
        name = f"map_{name}"
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.c"
        src.write_text(text)
        code = text.encode()
        lib = cache_dir() / f"{name}_{_digest(code)}.so"
        if not lib.exists():
            _notice_once()
            lib.parent.mkdir(parents=True, exist_ok=True)
            part = lib.with_suffix(f".{os.getpid()}.part")
            proc = subprocess.run([cc, *CFLAGS, str(src), "-o", str(part), "-lm"],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                part.unlink(missing_ok=True)
                if not _WARNED:
                    warnings.warn(f"codesign: compiling {name} failed ({proc.stderr[-300:]}); "
                                  f"using CasADi's interpreter", RuntimeWarning, stacklevel=2)
                    _WARNED = True
                return None
            os.replace(part, lib)             # atomic: concurrent processes never see half a file
    return lib
