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
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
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


def cache_stats() -> dict[str, float]:
    """What :func:`compile_function` did in this process so far: functions reused from memory, loaded from
    the disk cache, compiled, and the seconds spent (code generation, compilation and loading)."""
    return dict(_STATS)


def compile_function(f: ca.Function, *, flags: tuple[str, ...] = ("-O2",)) -> CompiledFunction:
    """Compile ``f`` to a shared library (cached) and load it.

    Args:
        f: a CasADi Function (SX or MX).
        flags: compiler optimisation flags.

    Returns:
        :class:`CompiledFunction`; ``function`` has the same signature as ``f``.
    """
    t0 = time.perf_counter()
    gen = ca.CodeGenerator(f"{f.name()}_gen", {"with_header": False})
    gen.add(f)
    source = gen.dump()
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
    if not cached:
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
                os.replace(out, lib)  # atomic: concurrent runs never load a half-written file
        except (OSError, subprocess.CalledProcessError) as exc:
            detail = getattr(exc, "stderr", "") or str(exc)
            return CompiledFunction(
                f, False, False, time.perf_counter() - t0, None, f"compilation failed: {detail[:200]}"
            )
    ext = ca.external(f.name(), str(lib))
    res = CompiledFunction(ext, True, cached, time.perf_counter() - t0, str(lib))
    _LOADED[key] = res
    _STATS["disk_hits" if cached else "compiled"] += 1
    _STATS["seconds"] += res.compile_time_s
    return res


def mapped(f: ca.Function, n: int) -> ca.Function:
    """``f`` mapped over n samples: on two threads from 256 samples on, serially below."""
    return f.map(n, "thread", 2) if n >= 256 else f.map(n)


def sample_columns(a: Any, n: int, k: int) -> np.ndarray:
    """(n, k) samples, or one (k,) row for all of them, as the (k, n) columns a mapped function takes."""
    arr = np.asarray(a, dtype=float)
    return np.broadcast_to(arr if arr.ndim == 2 else arr[None, :], (n, k)).T


def sample_rows(names: Sequence[str], outputs: Sequence[Any]) -> dict[str, np.ndarray]:
    """A mapped function's outputs by name: (n,) for scalars, (n, k) for vectors."""
    return {
        k: (np.asarray(v).ravel() if np.asarray(v).shape[0] == 1 else np.asarray(v).T)
        for k, v in zip(names, outputs, strict=True)
    }
