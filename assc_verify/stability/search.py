"""Searching for states where the Lyapunov function fails to decrease, and the derivation checks.

:func:`find_counterexample` asks hypothesis to find a state (t, e, de, W~,
tau_d) inside the operating domain, with ||tau_d|| within the disturbance
model, that lies in a claimed decrease region and where dL/dt >= 0.  The
search is targeted (``hypothesis.target`` pushes dL/dt up) and the example
it returns is shrunk to a minimal one.  Whatever the outcome, it comes out
of this search; nothing is decided in advance.
"""

from __future__ import annotations

import contextlib
import random
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from hypothesis import HealthCheck, find, settings, target
from hypothesis import strategies as st
from hypothesis.control import currently_in_test_context
from hypothesis.errors import NoSuchExample

from assc_verify.stability.constants import Domain, UUBConstants
from assc_verify.stability.lyapunov import ClosedLoop


@dataclass(frozen=True)
class Counterexample:
    """A state in a claimed decrease region where dL/dt >= 0."""

    t: float
    e: list[float]
    de: list[float]
    tau_d: list[float]
    Wt_norm: float
    s_norm: float
    dLdt: float
    beta: float
    W_hat: list[float] = field(default_factory=list)
    """The estimated weights at the state (column-major, one column of the centres' weights per joint)."""

    def to_dict(self) -> dict[str, Any]:
        """Every field, as results.json writes them."""
        return asdict(self)


def corrected_eta1(c: UUBConstants, beta_min: float) -> float:
    """||s|| above which dL/dt < 0 is guaranteed for a switching gain beta >= beta_min.

    From dL/dt <= -||s|| (lambda ||s|| - (eps_m + b_d - beta_min) + k (||W~|| - Wm/2)^2 - k Wm^2 / 4):
    eta1' = eta1 + max(0, eps_m + b_d - beta_min) / lambda_min(K).  It equals eta1 when beta >= eps_m + b_d.
    """
    return c.eta1 + max(0.0, c.eps_m + c.b_d - beta_min) / c.lambda_min_K


def _magnitude(lo: float, hi: float, zero: bool = True) -> st.SearchStrategy:
    """0 (if allowed), or log-uniform in [lo, hi]: dense near small values, where decrease is hardest."""
    logs = st.floats(np.log(lo), np.log(hi)).map(np.exp)
    return st.one_of(st.just(0.0), logs) if zero else logs


def _direction(n: int) -> st.SearchStrategy:
    return st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n)


def _state_strategy(
    dom: Domain, c: UUBConstants, joints: int, amplitude: float, s_lo: float, s_hi: float, s_zero: bool
) -> st.SearchStrategy:
    """(t, e, s, W~, tau_d) of a ``joints``-joint robot in the proof's coordinates; tau_d free in the box or
    aligned with sgn(s).

    ||s|| is drawn log-uniformly from s_lo (the threshold of the region searched) to s_hi.
    """
    return st.tuples(
        st.floats(0.0, dom.t_max),
        _direction(joints),
        _magnitude(1e-9, dom.e_max),
        _direction(joints),
        _magnitude(s_lo, s_hi, zero=s_zero),
        _direction(len(c.W)),
        _magnitude(1e-9, 3.0 * max(c.Wm, 1e-9)),
        st.booleans(),
        st.tuples(*[st.floats(-1.0, 1.0)] * joints),
    )


def _unit(v: Any) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    n = np.linalg.norm(a)
    return a / n if n > 0 else np.zeros_like(a)


def _decode(loop: ClosedLoop, c: UUBConstants, x: tuple, amplitude: float) -> tuple[Any, ...]:
    """(t, e, de, W_hat, tau_d) from a search example; de follows from s = de + L2 (e + L1 ebar)."""
    t, e_dir, e_mag, s_dir, s_mag, w_dir, w_mag, aligned, u = x
    g = loop.controller.gains
    e = e_mag * _unit(e_dir)
    s = s_mag * _unit(s_dir)
    z = e + g.L1 * (e - np.roll(e, -1))
    de = s - g.L2 * z
    W_hat = c.W_array - w_mag * _unit(w_dir)
    uu = np.abs(np.asarray(u)) * np.sign(s) if aligned else np.asarray(u)
    return t, e, de, W_hat, amplitude * uu


def _evaluate(loop: ClosedLoop, c: UUBConstants, x: tuple, beta: float | None, amplitude: float) -> dict[str, Any]:
    t, e, de, W_hat, tau_d = _decode(loop, c, x, amplitude)
    r: dict[str, Any] = loop.lyapunov(np.array([t]), e[None], de[None], W_hat[None], tau_d[None], c.W_array, beta)
    r["state"] = (t, e, de, W_hat, tau_d)
    return r


@contextlib.contextmanager
def without_local_constants() -> Iterator[None]:
    """hypothesis without the constants it collects from the "local" modules already imported.

    hypothesis (6.131 and later) draws some values from the literals of the modules in ``sys.modules``
    that it counts as local code, which includes a package installed with ``pip install -e``.  The state
    a search shrinks to then depends on which of this library's modules happen to be imported: the
    same search gave ||s|| = 0.00674 in a fresh process and 0.0183 after importing the report's
    modules.  hypothesis has no setting for it, so the collection is replaced by an
    empty pool for the search's duration (``hypothesis.internal``; left alone if that ever moves).
    """
    try:
        from hypothesis.internal.conjecture import providers
    except ImportError:  # pragma: no cover - a hypothesis without the providers module
        yield
        return
    original = getattr(providers, "_get_local_constants", None)
    empty = getattr(providers, "Constants", None)
    cache = getattr(getattr(providers, "CONSTANTS_CACHE", None), "cache", None)
    if original is None or empty is None or cache is None:  # pragma: no cover - a hypothesis without it
        yield
        return
    pool = empty(
        integers=providers.SortedSet(),
        floats=providers.SortedSet(key=providers.float_to_int),
        bytes=providers.SortedSet(),
        strings=providers.SortedSet(),
    )
    # the permitted constants are cached per choice type from whichever pool was current: forget them on
    # the way in and out, so neither this search nor a later one sees the other's pool
    cache.clear()
    providers._get_local_constants = lambda: pool
    try:
        yield
    finally:
        providers._get_local_constants = original
        cache.clear()


def search_states(
    strategy: st.SearchStrategy, fails: Any, *, examples: int, seed: int, first: tuple[Any, ...] = ()
) -> Any:
    """The library's one search for a state where a Lyapunov function fails to decrease: the states of
    ``first`` tried in order, then hypothesis's targeted search of ``strategy`` for one where ``fails`` (which
    may call ``hypothesis.target``) is true, shrunk to a minimal one; None where none fails.

    The paper's L on any robot (:func:`find_counterexample`) and a user's candidate
    (:func:`assc_verify.stability.candidate.search_decrease`) are both searched by it: the same settings (no
    example database, no deadline, no health check), the same seeded randomness and the same protection from
    the imported modules' constants (:func:`without_local_constants`).
    """
    for x in first:
        if fails(x):
            return x
    cfg = settings(max_examples=examples, database=None, deadline=None, suppress_health_check=list(HealthCheck))
    try:
        with without_local_constants():
            return find(strategy, fails, settings=cfg, random=random.Random(seed))
    except NoSuchExample:
        return None


def find_counterexample(
    loop: ClosedLoop,
    c: UUBConstants,
    *,
    beta: float | None,
    region: str = "paper",
    eta1: float | None = None,
    amplitude: float = 0.5,
    domain: Domain | None = None,
    examples: int = 300,
    seed: int = 0,
) -> Counterexample | None:
    """The shrunk counterexample to "dL/dt < 0 in the region", or None if the search finds none.

    Args:
        loop: the closed loop.
        c: its constants.
        beta: constant switching gain (the proof's eps_m + b_d) or None for the fuzzy gain.
        region: ``"paper"``: ||s|| > eta1 or ||W~||_F > eta2 (eqs. 16, 17); ``"corrected"``: ||s|| > eta1.
        eta1: the threshold on ||s|| (default c.eta1).
        amplitude: disturbance bound per joint [N m] (the scenario's).
        domain: operating domain (default the constants').
        examples: hypothesis examples.
        seed: seed of the search.
    """
    dom = domain or c.domain_spec()
    th = c.eta1 if eta1 is None else eta1

    def in_region(r: dict[str, np.ndarray]) -> bool:
        s, w = float(r["s_norm"][0]), float(r["Wt_norm"][0])
        return s > th or (region == "paper" and w > c.eta2)

    def fails(x: tuple) -> bool:
        r = _evaluate(loop, c, x, beta, amplitude)
        _, _, de, _, _ = r["state"]
        if np.abs(de).max() > dom.de_max or not in_region(r):  # outside the domain or the claimed region
            return False
        v = float(r["dLdt"][0])
        if currently_in_test_context():  # not for the explicit state tried before the search
            target(v, label="dL/dt")
        return v >= 0.0

    w_hi = 3.0 * max(c.Wm, 1e-9)  # the strategy's largest ||W~||_F
    # The paper's region is weakest on s = 0 with ||W~||_F > eta2, where the 'or' of eqs. (16)-(17) needs
    # the weight term alone to make L decrease.  Whether a random search lands exactly on s = 0 depends
    # on hypothesis's internals (its outcome was seen to change with the process's import history), so
    # that state is tried first, explicitly: the verdict does not rest on luck.
    w_corner = min(w_hi, 2.0 * c.eta2)  # well inside the claimed region ||W~||_F > eta2
    j, nw = loop.n, len(c.W)
    corner = (0.0, [0.0] * j, 1e-9, [1.0] + [0.0] * (j - 1), 0.0, [1.0] + [0.0] * (nw - 1), w_corner, False, (0.0,) * j)
    s_hi = max(10.0 * th, 1.0)
    s_lo = 1e-9 if region == "paper" else th * (1.0 + 1e-9)
    strategy = _state_strategy(dom, c, loop.n, amplitude, s_lo, s_hi, s_zero=region == "paper")
    first = (corner,) if region == "paper" and w_corner > c.eta2 else ()
    x = search_states(strategy, fails, examples=examples, seed=seed, first=first)
    if x is None:
        return None
    r = _evaluate(loop, c, x, beta, amplitude)
    t, e, de, W_hat, tau_d = r["state"]
    return Counterexample(
        t=float(t),
        e=[float(v) for v in e],
        de=[float(v) for v in de],
        tau_d=[float(v) for v in tau_d],
        Wt_norm=float(r["Wt_norm"][0]),
        s_norm=float(r["s_norm"][0]),
        dLdt=float(r["dLdt"][0]),
        beta=float(c.beta_proof if beta is not None else np.nan),
        W_hat=[float(v) for v in W_hat],
    )


@dataclass(frozen=True)
class EquationCheck:
    """One displayed step of Sec. 2.4 checked at random states."""

    equation: str
    holds_as_printed: bool
    max_diff_printed: float | None
    corrected_holds: bool
    max_diff_corrected: float
    correct_form: str
    note: str

    def to_dict(self) -> dict[str, Any]:
        """Every field, as results.json writes them."""
        return asdict(self)


def derivation_checks(loop: ClosedLoop, c: UUBConstants, *, n: int = 2000, seed: int = 0) -> dict[str, EquationCheck]:
    """Eqs. (4), (10), (14), (15) at n random states of the domain, W~ up to 2 Wm, tau_d in the box.

    Equalities hold when both sides agree to 1e-9 of their scale; (15) holds when dL/dt does not
    exceed the bound at any state (with the proof's beta), and the fraction of states that break
    it with the fuzzy beta is reported.
    """
    rng = np.random.default_rng(seed)
    dom = c.domain_spec()
    t, e, de = dom.sample(n, rng, loop.n)
    d = rng.normal(size=(n, loop.nw))
    Wt = d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(0, 2 * c.Wm, (n, 1))
    assert c.W_array is not None  # set by UUBConstants itself
    W_hat = c.W_array[None] - Wt
    tau_d = rng.uniform(-0.5, 0.5, (n, loop.n))
    r = loop.evaluate(t, e, de, W_hat, tau_d, c.W_array, beta=c.beta_proof, Wm=c.Wm)
    rf = loop.evaluate(t, e, de, W_hat, tau_d, c.W_array, beta=None, Wm=c.Wm)

    def close(a: np.ndarray, b: np.ndarray) -> tuple[bool, float]:
        diff = float(np.abs(a - b).max())
        return diff <= 1e-9 * max(float(np.abs(b).max()), 1e-12), diff

    ok4, d4 = close(r["Msdot"], r["eq4_rhs"])
    ok10p, d10p = close(r["Msdot"], r["eq10_printed"])
    ok10c, d10c = close(r["Msdot"], r["eq10_corrected"])
    ok14c, d14c = close(r["dLdt"], r["eq14_corrected"])
    last_is_vector = r["eq14_last_term"].ndim == 2 and r["eq14_last_term"].shape[1] == loop.n
    viol = r["dLdt"] > r["eq15_bound"] + 1e-12 * np.maximum(1.0, np.abs(r["eq15_bound"]))
    viol_f = rf["dLdt"] > rf["eq15_bound"] + 1e-12 * np.maximum(1.0, np.abs(rf["eq15_bound"]))
    ok15e, d15e = close(r["eq15_bound"], r["eq15_equality"])
    return {
        "4": EquationCheck("4", ok4, d4, ok4, d4, "M ds/dt = -C s - tau + psi + tau_d", "as printed"),
        "10": EquationCheck(
            "10", ok10p, d10p, ok10c, d10c,
            "M ds/dt = -(K + C) s + W~^T phi + (eps + tau_d - beta sgn(s))",
            "the printed (-K + C) s has the sign of C wrong",
        ),
        "14": EquationCheck(
            "14", not last_is_vector and ok14c, None, ok14c, d14c,
            "dL/dt = -s^T K s + k ||s|| tr(W~^T (W - W~)) + s^T (eps + tau_d - beta sgn(s))",
            "the printed last term is a vector: the factor s^T is missing (W_M, W~_M read as W, W~)",
        ),
        "15": EquationCheck(
            "15", (not viol.any()) and ok15e, float(viol.mean()), ok15e, d15e,
            "dL/dt <= -lambda_min(K) ||s||^2 + k ||s|| ||W~|| (Wm - ||W~||) when beta >= ||eps + tau_d||_inf",
            f"holds with the proof's beta = eps_m + b_d at every state; with the fuzzy beta it fails at "
            f"{viol_f.mean():.1%} of the states",
        ),
    }  # fmt: skip
