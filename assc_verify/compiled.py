"""CasADi functions compiled to C and cached on disk between runs.

CasADi's own JIT (``{"jit": True}``) compiles again in every process; what a
user waits for includes that compile time.  This small layer, written by
hand because no library does exactly this, generates C with CasADi's
``CodeGenerator``, compiles it once with the system C compiler into a shared
library whose file name is a hash of the C source (so any change to the
function gives a new file), and loads it with ``casadi.external``.  Without a
C compiler it falls back to CasADi's virtual machine and says why.

Cache folder: ``$ASSC_VERIFY_CACHE``, else ``$XDG_CACHE_HOME/assc_verify``,
else ``~/.cache/assc_verify``.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class CompiledFunction:
    """A CasADi Function, compiled when possible.

    Attributes:
        function: the callable Function (external or the original).
        compiled: whether it runs compiled C.
        cached: whether the shared library came from the cache.
        compile_time_s: time spent generating and compiling in this process [s].
        library: path of the shared library, or None.
        note: why it is not compiled, if it is not.
    """

    function: ca.Function
    compiled: bool
    cached: bool
    compile_time_s: float
    library: str | None
    note: str = ""


def cache_dir() -> Path:
    """The folder that holds compiled libraries (created on demand)."""
    env = os.environ.get("ASSC_VERIFY_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "assc_verify"


def _compiler() -> str | None:
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


_LOADED: dict[str, CompiledFunction] = {}
_STATS = {"memory_hits": 0, "disk_hits": 0, "compiled": 0, "seconds": 0.0}

COMPILE_SECONDS_PER_BYTE = 5.6e-6
"""The C compiler's time per byte of generated source [s/byte], measured with :data:`FLAGS` on a 2-core
machine: 1.6 s for the two-link arm's 0.27 MB closed-loop block, 9.4 s for the UR5's 1.7 MB (about 170 s for
a 12-joint chain's 29 MB).  Only the announcement's estimate uses it."""

CompileListener = Callable[[str, int, float, Path], None]
_LISTENERS: list[CompileListener] = []


def on_compile(listener: CompileListener) -> Callable[[], None]:
    """Call ``listener(name, source_bytes, estimated_seconds, cache_folder)`` before each compilation that the
    cache cannot spare (a first use), so that a command can say what it is waiting for; returns what removes
    the listener.  Numerical code never prints: the command line registers the printer."""
    _LISTENERS.append(listener)
    return lambda: _LISTENERS.remove(listener) if listener in _LISTENERS else None


def cache_stats() -> dict[str, float]:
    """What :func:`compile_function` did in this process so far: functions reused from memory, loaded from
    the disk cache, compiled, and the seconds spent (code generation, compilation and loading)."""
    return dict(_STATS)


def _avx(cpuinfo: Path = Path("/proc/cpuinfo"), machine: str | None = None) -> bool:
    """Whether this is an x86-64 processor with AVX (read from Linux's /proc/cpuinfo; elsewhere: no)."""
    if (platform.machine() if machine is None else machine).lower() not in ("x86_64", "amd64"):
        return False
    try:
        text = cpuinfo.read_text()
    except OSError:
        return False
    return any(line.startswith("flags") and "avx" in line.partition(":")[2].split() for line in text.splitlines())


#: Compiler flags of every compiled function.
#:
#: * ``-fno-semantic-interposition`` lets the compiler inline the small helpers CasADi's code generator
#:   emits as global functions (``casadi_sq``, ``casadi_sign``, ``casadi_copy``, ...): in a shared library
#:   each call to them would otherwise go through the procedure linkage table, and cannot be inlined.
#:   Same operations, same numbers; the closed loops run 15-20 % faster.
#: * ``-ffp-contract=off``: no multiplication and addition fused into one rounding, so that the numbers do
#:   not depend on the instruction set.
#: * ``-mavx`` where the processor has it: the same scalar operations in AVX's three-operand encoding
#:   (fewer register copies; about 4 % off a fast-engine run).  It has no fused multiply-add, and the
#:   flag is part of the cache key, so a library is only loaded where it was compiled for.
FLAGS = ("-O2", "-fno-semantic-interposition", "-ffp-contract=off", *(("-mavx",) if _avx() else ()))

_LIBM_MINMAX = (
    ("  return fmax(x, y);", "  return (x > y || y != y) ? x : y;"),
    ("  return fmin(x, y);", "  return (x < y || y != y) ? x : y;"),
)


def inline_minmax(source: str) -> str:
    """CasADi's ``casadi_fmax``/``casadi_fmin`` with comparisons instead of calls to libm's fmax/fmin.

    The compiler may not inline fmax/fmin (their NaN rules), so each clamp in a closed loop is a library
    call with the caller's registers saved around it.  The comparisons return the larger (smaller)
    argument, the second one when the two are equal, and the other argument when one is NaN: C99's
    fmax/fmin, with the sign of a zero result taken as x86-64's glibc takes it (C99 leaves it open).
    Code without those helpers is returned unchanged.
    """
    for call, inline in _LIBM_MINMAX:
        source = source.replace(call, inline)
    return source


_INTERPN_HEAD = (
    "void casadi_interpn(casadi_real* res, casadi_int ndim, const casadi_real* grid, const casadi_int* offset, "
    "const casadi_real* values, const casadi_real* x, const casadi_int* lookup_mode, casadi_int m, "
    "casadi_int* iw, casadi_real* w) {\n"
)
_INTERP1 = """  if (ndim == 1 && m == 1) {
    /* one dimension, one output: the general loop below, unrolled (the same operations in the same order) */
    casadi_real xi, a, r;
    const casadi_real* g;
    casadi_int j;
    xi = x ? x[0] : 0;
    g = grid + offset[0];
    j = casadi_low(xi, g, offset[1] - offset[0], lookup_mode[0]);
    a = (xi - g[j]) / (g[j + 1] - g[j]);
    r = 0;
    r += (1 - a) * values[j];
    r += a * values[j + 1];
    res[0] = r;
    return;
  }
"""


def specialise_interpolation(source: str) -> str:
    """CasADi's n-dimensional ``casadi_interpn`` with a path for one dimension and one output.

    The general routine finds the interval, clears a corner index, then visits the 2^n corners with a
    weight each; for a one-dimensional table (the fuzzy gain's) that is three helper calls and two loops
    around two multiply-adds, and it took a fifth of a fast-engine run.  The added path performs the
    loop's own operations for n = 1 in its order: the weight (x - g_j) / (g_(j+1) - g_j), then
    0 + (1 - a) v_j, then + a v_(j+1).  Code without the routine is returned unchanged.
    """
    return source.replace(_INTERPN_HEAD, _INTERPN_HEAD + _INTERP1)


def compile_function(f: ca.Function, *, flags: tuple[str, ...] = FLAGS) -> CompiledFunction:
    """Compile ``f`` to a shared library (cached) and load it.

    Args:
        f: a CasADi Function (SX or MX).
        flags: compiler flags (default :data:`FLAGS`).

    Returns:
        :class:`CompiledFunction`; ``function`` has the same signature as ``f``.
    """
    t0 = time.perf_counter()
    gen = ca.CodeGenerator(f"{f.name()}_gen", {"with_header": False})
    gen.add(f)
    source = specialise_interpolation(inline_minmax(gen.dump()))
    cc = _compiler()
    key = hashlib.sha256((source + repr(flags) + (cc or "")).encode()).hexdigest()[:20]
    if key in _LOADED:
        _STATS["memory_hits"] += 1
        _STATS["seconds"] += time.perf_counter() - t0
        return _LOADED[key]
    if cc is None:
        return CompiledFunction(f, False, False, 0.0, None, "no C compiler found (cc, gcc, clang)")
    folder = cache_dir()
    lib = folder / f"{f.name()}_{key}.so"
    cached = lib.is_file()
    if cached:
        loaded, why = _load_verified(f, lib)
        if loaded is not None:
            return _keep(key, CompiledFunction(loaded, True, True, time.perf_counter() - t0, str(lib)), cached=True)
        if why != NO_CHECKSUM:  # a library of an older version has none: compiled again without a word
            warnings.warn(
                f"compiled-code cache: {lib.name} {why}; compiling it again", CompiledCacheWarning, stacklevel=2
            )
        cached = False
    if not cached:
        for listener in list(_LISTENERS):
            listener(f.name(), len(source), len(source) * COMPILE_SECONDS_PER_BYTE, folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=folder) as tmp:
                c_file = Path(tmp) / f"{f.name()}.c"
                c_file.write_text(source)
                out = Path(tmp) / lib.name
                subprocess.run(
                    [cc, *flags, "-fPIC", "-shared", str(c_file), "-o", str(out), "-lm"],
                    check=True,
                    capture_output=True,
                    text=True,
                )
                digest = Path(tmp) / (lib.name + ".sha256")
                digest.write_text(_file_digest(out))
                os.replace(digest, _digest_path(lib))  # the checksum first: a library never stands unverifiable
                os.replace(out, lib)  # atomic: concurrent runs never load a half-written file
        except (OSError, subprocess.CalledProcessError) as exc:
            detail = getattr(exc, "stderr", "") or str(exc)
            return CompiledFunction(
                f, False, False, time.perf_counter() - t0, None, f"compilation failed: {detail[:200]}"
            )
    ext, why = _load_verified(f, lib)
    if ext is None:  # pragma: no cover - a library compiled a moment ago that does not load is a bug
        raise RuntimeError(f"the library just compiled for {f.name()} {why}")
    return _keep(key, CompiledFunction(ext, True, False, time.perf_counter() - t0, str(lib)), cached=False)


NO_CHECKSUM = "has no readable checksum beside it"


class CompiledCacheWarning(UserWarning):
    """A library in the compiled-code cache failed its check (checksum, loading or signature); it is compiled
    again."""


def _digest_path(lib: Path) -> Path:
    return lib.with_name(lib.name + ".sha256")


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load_verified(f: ca.Function, lib: Path) -> tuple[ca.Function | None, str]:
    """The cached library of ``f`` loaded, if it is what was compiled: its SHA-256 is the one written beside it
    when it was compiled, it loads, and it has ``f``'s inputs and outputs (names and sparsity patterns).
    Otherwise (None, why): a truncated, replaced or foreign file is never run."""
    try:
        expected = _digest_path(lib).read_text(encoding="ascii").strip()
        actual = _file_digest(lib)
    except (OSError, UnicodeDecodeError):
        return None, NO_CHECKSUM
    if expected != actual:
        return None, "does not match its checksum (changed since it was compiled)"
    try:
        ext = ca.external(f.name(), str(lib))
    except RuntimeError as exc:
        return None, f"does not load ({' '.join(str(exc).split())[:120]})"
    same = (
        ext.name_in() == f.name_in()
        and ext.name_out() == f.name_out()
        and all(ext.sparsity_in(i) == f.sparsity_in(i) for i in range(f.n_in()))
        and all(ext.sparsity_out(i) == f.sparsity_out(i) for i in range(f.n_out()))
    )
    return (ext, "") if same else (None, "has other inputs or outputs than the function")


def _keep(key: str, res: CompiledFunction, *, cached: bool) -> CompiledFunction:
    _LOADED[key] = res
    _STATS["disk_hits" if cached else "compiled"] += 1
    _STATS["seconds"] += res.compile_time_s
    return res


def mapped(f: ca.Function, n: int) -> ca.Function:
    """``f`` mapped over n samples: on two threads from 256 samples on, serially below."""
    return f.map(n, "thread", 2) if n >= 256 else f.map(n)


class SampleMap:
    """A function of one sample, evaluated at n samples directly on NumPy memory.

    Calling a CasADi Function from Python converts each NumPy argument to a DM
    and each result back, at about 0.1 us per number (measured with CasADi
    3.8); for 100,000 closed-loop states (58 numbers in and out each) that is
    0.5 s around 0.05 s of compiled evaluation.  CasADi's
    ``Function.buffer()`` binds memory instead: an (n, k) C-ordered array holds
    the k-vectors of n samples back to back, which is exactly the column-major
    (k, n) input of the mapped function, so nothing is converted.  A buffer is
    made once per thread and bound again at each call (making one costs a few
    microseconds for a small function, but about 2 ms for a block of a run, whose
    working memory it allocates: 2 s of a 1,000 s run, made per call), so one
    SampleMap may serve several threads.

    Args:
        f: a function of one sample whose inputs are dense.
        n: the number of samples.

    Calling it with one argument per input, each (n, k) samples, one (k,) row
    for all samples, or a number (k = 1: also (n,)), for a column-vector input,
    and (n, rows, cols) samples or one (rows, cols) matrix for a matrix input,
    gives one array per output:
    (n,) for scalars, (n, k) for column vectors, (n, rows, cols) for matrices
    (structural zeros filled in), the same values as calling ``f.map(n)``;
    n = 0 gives empty arrays.
    """

    def __init__(self, f: ca.Function, n: int) -> None:
        for i in range(f.n_in()):
            if f.size2_in(i) < 1 or not f.sparsity_in(i).is_dense():
                raise ValueError(f"SampleMap: input {f.name_in(i)!r} of {f.name()!r} is not dense")
        if n < 0:
            raise ValueError(f"SampleMap: {n} samples")
        self.n = n
        self.function = mapped(f, n) if n > 0 else None  # CasADi maps over one sample at least
        self._in = [(f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        self._out = [f.sparsity_out(i) for i in range(f.n_out())]
        self._local = threading.local()

    def __getstate__(self) -> dict[str, Any]:
        """A thread's buffer does not travel; the receiving process makes its own."""
        return {k: v for k, v in self.__dict__.items() if k != "_local"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._local = threading.local()

    def __call__(self, *args: Any) -> list[np.ndarray]:
        n = self.n
        if len(args) != len(self._in):
            raise TypeError(f"SampleMap: {len(args)} arguments for {len(self._in)} inputs")
        if self.function is None:
            return [self._shape(np.empty((0, sp.nnz())), sp) for sp in self._out]
        made = getattr(self._local, "buffer", None)
        if made is None:
            made = self._local.buffer = self.function.buffer()
        buf, run = made
        inputs = []
        for i, (a, (k, cols)) in enumerate(zip(args, self._in, strict=True)):
            arr = np.asarray(a, dtype=float)
            if cols == 1:
                arr = np.ascontiguousarray(np.broadcast_to(arr.reshape(-1, 1) if k == 1 else arr, (n, k)))
            else:  # each sample's matrix column by column: (n, cols, rows) in C order
                arr = np.ascontiguousarray(np.swapaxes(np.broadcast_to(arr, (n, k, cols)), 1, 2))
            inputs.append(arr)
            buf.set_arg(i, memoryview(arr))  # type: ignore[call-arg,arg-type]  # CasADi's stub omits the size
        raw = [np.empty((n, sp.nnz())) for sp in self._out]
        for i, r in enumerate(raw):
            buf.set_res(i, memoryview(r))  # type: ignore[call-arg,arg-type]  # CasADi's stub omits the size
        run()  # ``inputs`` and ``raw`` hold the bound memory until here
        return [self._shape(r, sp) for r, sp in zip(raw, self._out, strict=True)]

    @staticmethod
    def _shape(raw: np.ndarray, sp: ca.Sparsity) -> np.ndarray:
        n, rows, cols = raw.shape[0], sp.size1(), sp.size2()
        if sp.is_dense():
            dense = raw
        else:
            dense = np.zeros((n, rows * cols))
            dense[:, np.asarray(sp.find(), dtype=int)] = raw
        if rows * cols == 1:
            return dense.reshape(n)
        if cols == 1:
            return dense
        return dense.reshape(n, cols, rows).transpose(0, 2, 1)
