"""Compiled CasADi functions: same numbers as the virtual machine, cached, and a fallback without a compiler."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from assc_verify import compiled


def _function(name: str) -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [ca.vertcat(ca.sin(x[0]) * x[1], ca.exp(x[2]) / (1 + x[0] ** 2))])


@pytest.fixture()
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ASSC_VERIFY_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(compiled, "_LOADED", {})
    return tmp_path / "cache"


def _needs_a_compiler() -> None:
    """Skip where no C compiler is installed: what these tests check (a compiled library, its cache and its
    numbers) does not exist there; the library then runs CasADi's virtual machine, which
    test_without_a_compiler_it_falls_back checks on every machine.  With a compiler, a failed compilation
    fails the test instead of skipping it."""
    if compiled._compiler() is None:
        pytest.skip("needs a C compiler ($CC, or cc, gcc or clang on the PATH); none is installed here")


def test_compiled_equals_virtual_machine_and_is_cached(fresh_cache, monkeypatch) -> None:
    """Compiled C against CasADi's virtual machine at 100 points: 1e-15 relative (same operations)."""
    _needs_a_compiler()
    f = _function("f_test_cache")
    first = compiled.compile_function(f)
    assert first.compiled, first.note
    assert not first.cached and first.library and first.library.startswith(str(fresh_cache))
    X = np.random.default_rng(0).normal(size=(3, 100))
    assert np.allclose(np.asarray(first.function.map(100)(X)), np.asarray(f.map(100)(X)), rtol=1e-15, atol=0)
    monkeypatch.setattr(compiled, "_LOADED", {})  # as a new process would
    second = compiled.compile_function(f)
    assert second.compiled and second.cached and second.library == first.library


def test_a_changed_function_gets_a_new_library(fresh_cache) -> None:
    _needs_a_compiler()
    a = compiled.compile_function(_function("f_a"))
    x = ca.SX.sym("x", 3)
    b = compiled.compile_function(ca.Function("f_a", [x], [2 * x]))
    assert a.compiled and b.compiled and a.library != b.library


def test_without_a_compiler_it_falls_back(fresh_cache, monkeypatch) -> None:
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    f = _function("f_nocc")
    res = compiled.compile_function(f)
    assert not res.compiled and "no C compiler" in res.note
    assert res.function is f and not res.cached and res.compile_time_s == 0.0 and res.library is None


def test_a_compiler_on_the_path_is_used(fresh_cache, monkeypatch) -> None:
    """With CC unset, cc/gcc/clang on the PATH is found and the function runs compiled; the library's
    name is the function's name and 20 hex digits of the source's hash."""
    import re

    monkeypatch.delenv("CC", raising=False)
    _needs_a_compiler()
    res = compiled.compile_function(_function("f_found"))
    assert res.compiled and not res.cached and res.note == "" and 0.0 < res.compile_time_s < 120.0
    assert re.fullmatch(r"f_found_[0-9a-f]{20}\.so", Path(res.library).name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.compiled = False  # type: ignore[misc]


def test_the_cache_folder(monkeypatch, tmp_path) -> None:
    """$ASSC_VERIFY_CACHE, else $XDG_CACHE_HOME/assc_verify, else ~/.cache/assc_verify."""
    monkeypatch.setenv("ASSC_VERIFY_CACHE", str(tmp_path / "own"))
    assert compiled.cache_dir() == tmp_path / "own"
    monkeypatch.delenv("ASSC_VERIFY_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compiled.cache_dir() == tmp_path / "xdg" / "assc_verify"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert compiled.cache_dir() == tmp_path / "home" / ".cache" / "assc_verify"


def test_a_nested_cache_folder_is_created_and_reused(monkeypatch, tmp_path) -> None:
    _needs_a_compiler()
    monkeypatch.setenv("ASSC_VERIFY_CACHE", str(tmp_path / "a" / "b" / "c"))
    monkeypatch.setattr(compiled, "_LOADED", {})
    assert compiled.compile_function(_function("f_nested_1")).compiled
    assert compiled.compile_function(_function("f_nested_2")).compiled  # the folder exists now


def test_a_cache_folder_that_cannot_be_made_falls_back(monkeypatch, tmp_path) -> None:
    _needs_a_compiler()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("ASSC_VERIFY_CACHE", str(blocker / "cache"))
    monkeypatch.setattr(compiled, "_LOADED", {})
    f = _function("f_blocked")
    res = compiled.compile_function(f)
    assert not res.compiled and res.function is f and res.note.startswith("compilation failed")


def test_a_failing_compiler_falls_back_and_says_why(fresh_cache, monkeypatch, tmp_path) -> None:
    """A compiler that fails: the virtual machine instead, with the compiler's own message (text, at most
    200 characters of it) in the note, and the time it took."""
    script = tmp_path / "badcc"
    script.write_text("#!/bin/sh\necho 'boom: this compiler refuses' >&2\n" + "echo " + "x" * 300 + " >&2\nexit 1\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    import time

    f = _function("f_badcc")
    t0 = time.perf_counter()
    res = compiled.compile_function(f)
    wall = time.perf_counter() - t0
    assert not res.compiled and not res.cached and res.function is f and res.library is None
    assert 0.0 <= res.compile_time_s <= wall
    assert res.note.startswith("compilation failed: boom: this compiler refuses") and "b'" not in res.note
    assert len(res.note) == len("compilation failed: ") + 200
    assert 0.0 <= res.compile_time_s < 60.0


def test_cache_stats_count_what_happened(fresh_cache, monkeypatch) -> None:
    """Compiled once, then reused from memory, then (as in a new process) loaded from the disk: one more of
    each, and the seconds grow by what the calls took."""
    import time

    _needs_a_compiler()

    def step(new_object: bool) -> dict[str, float]:
        before, t0 = compiled.cache_stats(), time.perf_counter()
        res = compiled.compile_function(_function("f_stats"))
        wall, after = time.perf_counter() - t0, compiled.cache_stats()
        assert res.compiled and (not new_object or 0.0 <= res.compile_time_s <= wall)  # a memory hit keeps its own
        assert 0.0 < after["seconds"] - before["seconds"] <= wall
        return {k: after[k] - before[k] for k in ("compiled", "memory_hits", "disk_hits")}

    assert step(True) == {"compiled": 1, "memory_hits": 0, "disk_hits": 0}
    assert step(False) == {"compiled": 0, "memory_hits": 1, "disk_hits": 0}
    monkeypatch.setattr(compiled, "_LOADED", {})
    assert step(True) == {"compiled": 0, "memory_hits": 0, "disk_hits": 1}


def test_cache_stats_start_at_zero_in_a_new_process() -> None:
    import subprocess
    import sys

    code = "from assc_verify import compiled; print(compiled.cache_stats())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == str({"memory_hits": 0, "disk_hits": 0, "compiled": 0, "seconds": 0.0})


def test_mapped_uses_two_threads_from_256_samples() -> None:
    x = ca.SX.sym("x")
    f = ca.Function("double_it", [x], [2 * x])
    assert compiled.mapped(f, 255).class_name() == "Map"
    for n in (256, 1000):
        big = compiled.mapped(f, n)
        assert big.class_name() == "ThreadMap" and big.info()["n"] == 2


def _several_outputs() -> ca.Function:
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y")
    return ca.Function(
        "several",
        [x, y],
        [ca.sumsqr(x) * y, ca.sin(x) + y, ca.diag(x), ca.horzcat(x, y * x)],  # diag(x): structural zeros
    )


@pytest.mark.parametrize("n", [1, 5, 300])  # 300: the two-thread map
def test_sample_map_equals_casadis_own_call(n) -> None:
    """SampleMap (NumPy memory bound to a FunctionBuffer) against CasADi's Python call of f.map(n) with
    DM conversion: the same compiled operations on the same numbers, so equal to the last bit, with vectors,
    scalars, matrices and structural zeros, one row for all samples and one number for all samples."""
    f = _several_outputs()
    rng = np.random.default_rng(n)
    X, y = rng.normal(size=(n, 3)), rng.normal(size=n)
    ref = [np.asarray(v) for v in f.map(n)(X.T, y.reshape(1, -1))]
    got = compiled.SampleMap(f, n)(X, y)
    assert np.array_equal(got[0], ref[0].ravel())
    assert np.array_equal(got[1], ref[1].T)
    assert np.array_equal(got[2], ref[2].reshape(3, n, 3).transpose(1, 0, 2))
    assert np.array_equal(got[3], ref[3].reshape(3, n, 2).transpose(1, 0, 2))
    assert got[2][0, 0, 1] == 0.0 and got[2][0, 1, 1] == X[0, 1]
    row = compiled.SampleMap(f, n)(X[0], 2.0)
    assert np.array_equal(row[1], np.broadcast_to(np.sin(X[0]) + 2.0, (n, 3)))


def test_sample_map_refuses_what_it_cannot_bind() -> None:
    """Wrong sample shapes, the wrong number of arguments and matrix inputs are refused, not read past."""
    f = _several_outputs()
    m = compiled.SampleMap(f, 4)
    with pytest.raises(ValueError):
        m(np.zeros((3, 3)), 1.0)  # 3 samples for 4
    with pytest.raises(TypeError, match="1 arguments for 2 inputs"):
        m(np.zeros((4, 3)))
    with pytest.raises(TypeError, match="3 arguments for 2 inputs"):
        m(np.zeros((4, 3)), 1.0, 2.0)
    A = ca.SX.sym("A", ca.Sparsity.diag(2))
    with pytest.raises(ValueError, match="not dense"):
        compiled.SampleMap(ca.Function("g", [A], [ca.trace(A)]), 4)
    Z = ca.SX.sym("Z", 3, 0)
    with pytest.raises(ValueError, match="not dense"):
        compiled.SampleMap(ca.Function("g0", [Z], [ca.SX(1, 1)]), 4)
    with pytest.raises(ValueError, match="-1 samples"):
        compiled.SampleMap(f, -1)
    empty = compiled.SampleMap(f, 0)(np.zeros((0, 3)), np.zeros(0))
    assert [a.shape for a in empty] == [(0,), (0, 3), (0, 3, 3), (0, 3, 2)]


def test_inlined_min_and_max_give_what_libm_gives(fresh_cache) -> None:
    """fmax/fmin compiled with the inlined comparisons against CasADi's virtual machine (C's fmax/fmin)
    on ordered pairs, equal pairs, infinities and NaNs: the same values, and NaN only where both are NaN;
    the generated code must still contain the helpers the replacement looks for, or the loops would
    silently go back to library calls."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("minmax_test", [x, y], [ca.fmax(x, y), ca.fmin(x, y)])
    gen = ca.CodeGenerator("minmax_gen", {"with_header": False})
    gen.add(f)
    source = gen.dump()
    for call, inline in compiled._LIBM_MINMAX:
        assert call in source
        assert call not in compiled.inline_minmax(source) and inline in compiled.inline_minmax(source)
    _needs_a_compiler()
    c = compiled.compile_function(f)
    assert c.compiled, c.note
    nan, inf = float("nan"), float("inf")
    values = [-2.0, -0.0, 0.0, 1.5, 1e308, -inf, inf, nan]
    for a in values:
        for b in values:
            got = [float(v) for v in c.function(a, b)]
            ref = [float(v) for v in f(a, b)]
            for g, r in zip(got, ref, strict=True):
                assert (np.isnan(g) and np.isnan(r)) or g == r, (a, b, got, ref)


def test_sample_map_shapes_of_row_and_empty_outputs_and_an_empty_input() -> None:
    """A 1 x 2 row comes back as (n, 1, 2), a 3 x 0 block as (n, 3, 0), and an input with no entries
    takes an empty array."""
    x, e = ca.SX.sym("x", 2), ca.SX.sym("e", 0)
    f = ca.Function("shapes", [x, e], [x.T, ca.SX(3, 0), ca.sum1(x)])
    X = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    row, empty, total = compiled.SampleMap(f, 3)(X, np.zeros(0))
    assert row.shape == (3, 1, 2) and np.array_equal(row[:, 0, :], X)
    assert empty.shape == (3, 3, 0)
    assert np.array_equal(total, X.sum(axis=1))


def test_one_sample_map_serves_several_threads() -> None:
    """Four threads calling one SampleMap (a buffer per call) get the single-threaded results, bit for bit."""
    import threading

    f = _several_outputs()
    n = 400
    rng = np.random.default_rng(3)
    X, y = rng.normal(size=(n, 3)), rng.normal(size=n)
    m = compiled.SampleMap(f, n)
    ref = m(X, y)
    wrong: list[int] = []

    def work() -> None:
        for _ in range(50):
            if not all(np.array_equal(a, b) for a, b in zip(m(X, y), ref, strict=True)):
                wrong.append(1)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert wrong == []


@pytest.mark.parametrize("n", [1, 3])
def test_sample_map_takes_matrix_inputs_column_by_column(n) -> None:
    """A 2 x 3 matrix input, per sample or one for all, against CasADi's own call: equal to the last bit."""
    A, v = ca.SX.sym("A", 2, 3), ca.SX.sym("v", 3)
    f = ca.Function("matrix_in", [A, v], [ca.mtimes(A, v), A.T])
    rng = np.random.default_rng(n)
    As, vs = rng.normal(size=(n, 2, 3)), rng.normal(size=(n, 3))
    got_Av, got_At = compiled.SampleMap(f, n)(As, vs)
    for j in range(n):
        Av, At = (np.asarray(o) for o in f(As[j], vs[j]))
        assert np.array_equal(got_Av[j], Av.ravel()) and np.array_equal(got_At[j], At)
    one = compiled.SampleMap(f, n)(As[0], vs)[1]
    assert np.array_equal(one, np.broadcast_to(As[0].T, (n, 3, 2)))


def test_avx_is_read_from_the_processors_flags(tmp_path) -> None:
    """-mavx only where an x86-64 processor lists the avx flag (not avx2 or avx512f alone, not another
    field, not a line without its colon, not another architecture, not a missing file); no fused
    multiply-add on any machine."""
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx avx2\n")
    assert compiled._avx(info, "x86_64") and compiled._avx(info, "AMD64")
    assert not compiled._avx(info, "aarch64")
    info.write_text("processor\t: 0\nflags\t\t: fpu sse2 avx2 avx512f\nmodel name\t: avx\n")
    assert not compiled._avx(info, "x86_64")
    assert not compiled._avx(tmp_path / "missing", "x86_64")
    info.write_text("flags avx\n")  # no field separator: not a list of flags
    assert not compiled._avx(info, "x86_64")
    assert "-ffp-contract=off" in compiled.FLAGS
    assert ("-mavx" in compiled.FLAGS) == compiled._avx()


def test_the_one_dimensional_interpolation_gives_what_the_general_one_gives(fresh_cache) -> None:
    """A compiled table lookup with the one-dimensional path against CasADi's virtual machine (the
    general routine), for the exact and the binary interval search, at random points, at and next to
    every knot, at both ends and beyond them (extrapolated): the same numbers to the last bit; a
    two-dimensional table still takes the general routine; and the generated code must still contain the
    routine the path is added to, or the fast engine would silently go back to it."""
    rng = np.random.default_rng(5)
    u = np.linspace(0.0, 1.0, 201)
    c = np.cumsum(rng.uniform(-1, 1, u.size))
    x = ca.SX.sym("x")
    for mode in ("exact", "binary"):
        table = ca.interpolant(f"table_{mode}", "linear", [u], c, {"lookup_mode": [mode]})
        f = ca.Function(f"interp1_test_{mode}", [x], [table(x) * 1.0])
        gen = ca.CodeGenerator(f"interp1_{mode}_gen", {"with_header": False})
        gen.add(f)
        source = gen.dump()
        assert compiled._INTERPN_HEAD in source and compiled._INTERP1 in compiled.specialise_interpolation(source)
        _needs_a_compiler()
        cf = compiled.compile_function(f)
        assert cf.compiled, cf.note
        near = np.concatenate([u + d * np.spacing(u) for d in (-1, 0, 1)])
        pts = np.concatenate([rng.uniform(0, 1, 500), near, [-0.3, 1.7, 0.0, 1.0]])
        got = np.array([float(cf.function(p)) for p in pts])
        want = np.array([float(f(p)) for p in pts])
        np.testing.assert_array_equal(got, want)
    v = np.linspace(0.0, 1.0, 5)
    two = ca.interpolant("table_2d", "linear", [v, v], rng.uniform(size=25))
    y = ca.SX.sym("y", 2)
    f2 = ca.Function("interp2_test", [y], [two(y)])
    c2 = compiled.compile_function(f2)
    for p in rng.uniform(0, 1, (50, 2)):
        assert float(c2.function(p)) == float(f2(p))


_PROBE = """
import warnings
import casadi as ca
from assc_verify import compiled
x = ca.SX.sym("x", 2)
f = ca.Function("probe_fn", [x], [ca.sin(x) * 2], ["x"], ["y"])
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    c = compiled.compile_function(f)
print(c.cached, "|".join(str(m.message) for m in w), list(map(float, c.function(ca.DM([1.0, 2.0])).full().ravel())))
"""


def _probe(cache: Path) -> tuple[bool, str, list[float]]:
    """compile_function in a fresh process (a library loaded in this one must not be rewritten under it)."""
    import os
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env={**os.environ, "ASSC_VERIFY_CACHE": str(cache)},
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    cached, said, values = out.split(" ", 1)[0], *out.split(" ", 1)[1].rsplit(" [", 1)
    return cached == "True", said.strip(), [float(v) for v in values.rstrip("]").split(",")]


@pytest.mark.parametrize("lie", ["a changed byte", "garbage with its own checksum", "no checksum"])
def test_a_cached_library_that_lies_is_compiled_again(tmp_path: Path, lie: str) -> None:
    """Two computations of the probe function, sin(x) * 2 at (1, 2): from its library and by NumPy; a library
    whose bytes changed (checksum), that does not load, or that has no checksum is never run: it is compiled
    again (with a warning for the first two) and gives the same numbers."""
    _needs_a_compiler()
    expected = list(2.0 * np.sin([1.0, 2.0]))
    cached, said, values = _probe(tmp_path)
    assert not cached and said == "" and np.allclose(values, expected, rtol=1e-15)
    assert _probe(tmp_path)[0]  # the second process takes the verified library
    (lib,) = tmp_path.glob("probe_fn_*.so")
    if lie == "a changed byte":
        data = bytearray(lib.read_bytes())
        data[len(data) // 2] ^= 0xFF
        lib.write_bytes(bytes(data))
        why = "does not match its checksum"
    elif lie == "garbage with its own checksum":
        import hashlib

        lib.write_bytes(b"not a shared library")
        (tmp_path / (lib.name + ".sha256")).write_text(hashlib.sha256(b"not a shared library").hexdigest())
        why = "does not load"
    else:
        (tmp_path / (lib.name + ".sha256")).unlink()
        why = ""
    cached, said, values = _probe(tmp_path)
    assert not cached and np.allclose(values, expected, rtol=1e-15)
    assert (why in said and "compiling it again" in said) if why else said == ""
    assert _probe(tmp_path)[0]  # and the library compiled again is taken from then on
