"""Compiled CasADi functions: same numbers as the virtual machine, cached, and a fallback without a compiler."""

from __future__ import annotations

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


def test_compiled_equals_virtual_machine_and_is_cached(fresh_cache, monkeypatch) -> None:
    """Compiled C against CasADi's virtual machine at 100 points: 1e-15 relative (same operations)."""
    f = _function("f_test_cache")
    first = compiled.compile_function(f)
    if not first.compiled:
        pytest.skip(f"no C compiler on this machine: {first.note}")
    assert not first.cached and first.library and first.library.startswith(str(fresh_cache))
    X = np.random.default_rng(0).normal(size=(3, 100))
    assert np.allclose(np.asarray(first.function.map(100)(X)), np.asarray(f.map(100)(X)), rtol=1e-15, atol=0)
    monkeypatch.setattr(compiled, "_LOADED", {})  # as a new process would
    second = compiled.compile_function(f)
    assert second.compiled and second.cached and second.library == first.library


def test_a_changed_function_gets_a_new_library(fresh_cache) -> None:
    a = compiled.compile_function(_function("f_a"))
    x = ca.SX.sym("x", 3)
    b = compiled.compile_function(ca.Function("f_a", [x], [2 * x]))
    if a.compiled and b.compiled:
        assert a.library != b.library


def test_without_a_compiler_it_falls_back(fresh_cache, monkeypatch) -> None:
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(compiled.shutil, "which", lambda name: None)
    f = _function("f_nocc")
    res = compiled.compile_function(f)
    assert not res.compiled and "no C compiler" in res.note
    assert res.function is f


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
    A = ca.SX.sym("A", 2, 2)
    with pytest.raises(ValueError, match="not a dense column vector"):
        compiled.SampleMap(ca.Function("g", [A], [ca.trace(A)]), 4)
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
    c = compiled.compile_function(f)
    if not c.compiled:
        pytest.skip(f"no C compiler on this machine: {c.note}")
    nan, inf = float("nan"), float("inf")
    values = [-2.0, -0.0, 0.0, 1.5, 1e308, -inf, inf, nan]
    for a in values:
        for b in values:
            got = [float(v) for v in c.function(a, b)]
            ref = [float(v) for v in f(a, b)]
            for g, r in zip(got, ref, strict=True):
                assert (np.isnan(g) and np.isnan(r)) or g == r, (a, b, got, ref)
