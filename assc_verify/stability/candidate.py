"""Your own Lyapunov candidate: its exact derivative along a closed loop, and a search for where it fails.

A candidate is a function ``V(ops, t, phi, dphi, W, ref, model) -> scalar`` in a Python file, written with the
backend ``ops`` (:mod:`assc_verify.control.ops`): ``ref`` is (phi_d, dphi_d, ddphi_d) at t, ``W`` the law's
adaptive weights (empty for a fixed law) and ``model(phi, dphi)`` the nominal (M, C, G, F).  Along the closed
loop of a law (a built-in one or a user's, :mod:`assc_verify.control.user`) on a robot's model, without
disturbance,

    M ddphi = tau - C dphi - G - F,   dW/dt = the law's weight rate,
    dV/dt = dV/dt|_explicit + grad_x V . (dphi, ddphi, dW/dt),   x = (phi, dphi, W),

is CasADi's exact derivative of the candidate's own expression.  hypothesis then searches a stated region (a
box of the state and of t, optionally outside a ball of the tracking error e = phi_d - phi) for a state
where dV/dt > 0, pushing dV/dt up (``hypothesis.target``) and shrinking what it finds.  dV/dt is computed in
double precision, then a state counts only where the same expression evaluated on arb balls (outward rounding,
:mod:`assc_verify.certify.interval`) at that state is above 0, so that a derivative that is not positive in
exact arithmetic (dV/dt = -dq^T Kd dq at a tiny dq, whose damping torque is lost against G in doubles) is not
reported for its rounding.  The reference is the robot's own path, or a set point.

Where the search finds nothing, that is a search, not a proof: :func:`certify_decrease` is the proof, the
certified branch and bound of :mod:`assc_verify.certify` on the same expression over the whole region (practical
for a few coordinates: a fixed configuration's rates, a narrow box of angles).
"""

from __future__ import annotations

import random
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import OptionError, UserModelError

Array = NDArray[np.float64]

ROUNDING = 1e-9
"""A state counts as dV/dt > 0 only above this times the sum of the derivative's terms' magnitudes (and, for an
exact derivative, only where its enclosure on arb balls at the state is above 0)."""


@dataclass(frozen=True)
class Region:
    """Where the candidate is claimed to decrease.

    Attributes:
        phi_lower, phi_upper: the joint angles' box [rad] (the model's coordinates).
        rate: |dphi_i| <= rate [rad/s].
        weight: |W_i| <= weight (the adaptive weights; unused by a fixed law).
        t_max: t in [0, t_max] [s].
        outside_error: only states with ||e|| >= this [rad] (0: the whole box but e = 0 and dphi = 0 both,
            the equilibrium, where dV/dt = 0).
        outside_rate: only states with ||de|| >= this [rad/s], de = dphi_d - dphi (for a candidate whose dV/dt
            is zero wherever the arm follows the reference's rate, as -dq^T Kd dq is).
        signal, outside_signal: only states where the law's named signal (one of its ``signals``, e.g. the
            sliding variable ``s``) has a norm >= outside_signal ("" for no such condition).
    """

    phi_lower: tuple[float, ...]
    phi_upper: tuple[float, ...]
    rate: float = 2.0
    weight: float = 1.0
    t_max: float = 50.0
    outside_error: float = 0.0
    outside_rate: float = 0.0
    signal: str = ""
    outside_signal: float = 0.0

    @classmethod
    def of_robot(cls, robot: Any, **kw: Any) -> Region:
        """The region over the robot's joint limits, in its dynamics model's coordinates (phi = T q), and ``kw``."""
        lo, hi = robot.angle_map.phi_box(robot.lower, robot.upper)
        return cls(tuple(float(v) for v in lo), tuple(float(v) for v in hi), **kw)

    def __post_init__(self) -> None:
        lo, hi = np.asarray(self.phi_lower, dtype=float), np.asarray(self.phi_upper, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 1 or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
            raise OptionError("region", (self.phi_lower, self.phi_upper), "needs finite joint bounds of one size")
        if np.any(lo > hi):
            raise OptionError("region", (self.phi_lower, self.phi_upper), "needs lower <= upper on every joint")
        for name in ("rate", "weight", "t_max", "outside_error", "outside_rate", "outside_signal"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise OptionError(name, v, "must be a finite number >= 0")


@dataclass(frozen=True)
class CandidateResult:
    """What the search found.

    Attributes:
        decreases: no state of the region with dV/dt > 0 was found.
        counterexample: the shrunk state (t, phi, dphi, W, V, dVdt, e_norm), or None.
        examples: hypothesis examples.
        controller, candidate: names.
        derivative: ``"exact"`` (CasADi's, of a candidate and a law written with ``ops``) or
            ``"central differences"`` (a NumPy-only candidate or law, with its stated error bound).
    """

    decreases: bool
    counterexample: dict[str, Any] | None
    examples: int
    controller: str
    candidate: str
    derivative: str = "exact"

    def to_dict(self) -> dict[str, Any]:
        return {
            "decreases": self.decreases,
            "counterexample": self.counterexample,
            "examples": self.examples,
            "controller": self.controller,
            "candidate": self.candidate,
            "derivative": self.derivative,
            "rounding": ROUNDING,
        }


def load_candidate(spec: str) -> Callable[..., Any]:
    """The candidate ``V`` of ``FILE.py:NAME`` (module docstring), imported from its own folder.

    Raises:
        UserModelError: the file does not import, or has no function NAME of seven arguments.
    """
    import inspect

    from assc_verify.dynamics.user import load_user_attribute

    def accepts(v: Any) -> bool:
        try:
            return inspect.isfunction(v) and len(inspect.signature(v).parameters) == 7
        except (TypeError, ValueError):
            return False

    _, value = load_user_attribute(spec, "lyapunov candidate", accepts)
    return value  # type: ignore[no-any-return]


def derivative_function(
    controller: Any, V: Callable[..., Any], robot: Any, setpoint: Any = None, name: str = "", signal: str = ""
) -> Any:
    """(V, dV/dt, :data:`ROUNDING` times the sum of dV/dt's terms' magnitudes, ||e||, ||de||, ||signal||) as a
    CasADi function of (t, phi, dphi, W); e = phi_d - phi [rad], de = dphi_d - dphi [rad/s], and the law's named
    signal (0 without one).

    Raises:
        UserModelError: the candidate fails on CasADi symbols or is not a scalar.
    """
    import casadi as ca

    from assc_verify.control.ops import CASADI
    from assc_verify.kinematics.references import reference_source

    who = name or getattr(V, "__name__", "V")
    n, nw = robot.n, controller.weight_count(robot.n)
    t = ca.SX.sym("t")
    phi, dphi, W = ca.SX.sym("phi", n), ca.SX.sym("dphi", n), ca.SX.sym("W", nw)
    ref: tuple[Any, Any, Any]
    if setpoint is None:
        source = reference_source(robot, None)
        ref = tuple(source.function()(t, ca.DM(source.vector())))  # type: ignore[assignment]
    else:
        ref = (ca.SX(ca.DM(np.asarray(setpoint, dtype=float))), ca.SX.zeros(n), ca.SX.zeros(n))
    phid, dphid, ddphid = ref
    p = ca.DM(np.asarray(robot.dynamics.nominal, dtype=float))
    ops = CASADI.with_model(robot.dynamics)
    g = controller.gain_values(ca.DM(controller.gain_vector()))
    out = controller.law(ops, g, phi, dphi, (phid, dphid, ddphid), W, p)
    M, C, G, F = robot.dynamics.casadi_terms(phi, dphi, p)
    ddphi = ca.solve(M, out.command - ca.mtimes(C, dphi) - G - F)

    def model(ph: Any, dph: Any) -> tuple[Any, Any, Any, Any]:
        return tuple(robot.dynamics.casadi_terms(ph, dph, p))  # type: ignore[return-value]

    try:
        v = V(ops, t, phi, dphi, W, (phid, dphid, ddphid), model)
        v = ca.SX(v) if isinstance(v, (int, float)) else v
        if not isinstance(v, ca.SX) or v.numel() != 1:
            raise TypeError(f"V must be one scalar; got {type(v).__name__} of {getattr(v, 'numel', lambda: '?')()}")
    except Exception as exc:  # the user's candidate on symbols: whatever it raises is the problem
        raise UserModelError(
            who, f"V on CasADi symbols raised {type(exc).__name__}: {exc}", "lyapunov candidate"
        ) from exc
    x = ca.vertcat(phi, dphi, W)
    f = ca.vertcat(dphi, ddphi, ca.vec(out.weight_rate)[:nw] if nw else ca.SX(0, 1))
    terms = ca.vertcat(ca.jacobian(v, t), ca.jacobian(v, x).T * f)
    dV = ca.sum1(terms)
    tol = ROUNDING * ca.sum1(ca.fabs(terms))
    sig = ca.norm_2(ca.vec(out.signals[signal])) if signal else ca.SX(0)
    norms = [ca.norm_2(phid - phi), ca.norm_2(dphid - dphi), sig]
    return ca.Function("candidate", [t, phi, dphi, W], [v, dV, tol, *norms])


class _NumpyLoop:
    """A law on a robot's model in NumPy: the reference at t (a set point, or the robot's path through its CasADi
    function), the nominal terms, and the law's output at a state."""

    def __init__(self, controller: Any, robot: Any, setpoint: Any) -> None:
        from assc_verify.control.ops import NUMPY
        from assc_verify.kinematics.references import reference_source

        self.controller, self.robot, self.n = controller, robot, robot.n
        self.p = np.asarray(robot.dynamics.nominal, dtype=float)
        self.ops = NUMPY.with_model(robot.dynamics)
        self.g = controller.gain_values(controller.gain_vector())
        self.setpoint = None if setpoint is None else np.asarray(setpoint, dtype=float)
        self.source = None if setpoint is not None else reference_source(robot, None)

    def ref(self, t: float) -> tuple[Array, Array, Array]:
        if self.source is None:
            assert self.setpoint is not None
            return self.setpoint, np.zeros(self.n), np.zeros(self.n)
        import casadi as ca

        out = self.source.function()(t, ca.DM(self.source.vector()))
        return tuple(np.asarray(o, dtype=float).ravel() for o in out)  # type: ignore[return-value]

    def model(self, ph: Any, dph: Any) -> tuple[Any, Any, Any, Any]:
        return tuple(self.robot.dynamics.numpy_terms(ph, dph, self.p))  # type: ignore[return-value]

    def law(self, t: float, phi: Array, dphi: Array, W: Array) -> Any:
        return self.controller.law(self.ops, self.g, phi, dphi, self.ref(t), W, self.p)


def _numpy_derivative(controller: Any, V: Callable[..., Any], robot: Any, setpoint: Any, who: str) -> Any:
    """(V, dV/dt, its error bound, ||e||, ||de||) of a candidate that runs in NumPy only: dV/dt by central differences
    along the closed loop's flow, D(h) = (V(t + h, x + h f) - V(t - h, x - h f)) / 2h, with h = 1e-4 times the
    state's scale.  Its error is estimated as |D(h) - D(2h)| (the truncation, second order) plus 8 eps
    max|V| / h (the rounding); a state counts only where dV/dt exceeds that."""
    loop = _NumpyLoop(controller, robot, setpoint)

    def value(t: float, phi: Array, dphi: Array, W: Array) -> float:
        try:
            v = np.asarray(V(loop.ops, t, phi, dphi, W, loop.ref(t), loop.model), dtype=float)
        except Exception as exc:  # the user's candidate: whatever it raises is the problem
            raise UserModelError(who, f"V raised {type(exc).__name__}: {exc}", "lyapunov candidate") from exc
        if v.size != 1:
            raise UserModelError(who, f"V must be one scalar; got shape {v.shape}", "lyapunov candidate")
        return float(v.ravel()[0])

    def flow(t: float, phi: Array, dphi: Array, W: Array) -> tuple[Array, Array, Array]:
        out = loop.law(t, phi, dphi, W)
        M, C, G, F = loop.model(phi, dphi)
        ddphi = np.linalg.solve(M, np.asarray(out.command, dtype=float) - C @ dphi - G - F)
        return dphi, ddphi, np.asarray(out.weight_rate, dtype=float)[: W.size]

    def fn(t: float, phi: Array, dphi: Array, W: Array) -> tuple[float, float, float, float, float]:
        phi, dphi, W = (np.asarray(a, dtype=float).ravel() for a in (phi, dphi, W))
        f = flow(t, phi, dphi, W)
        h0 = 1e-4 / max(1.0, float(np.max(np.abs(np.concatenate(f)))))

        def D(h: float) -> float:
            up = value(t + h, phi + h * f[0], dphi + h * f[1], W + h * f[2])
            down = value(t - h, phi - h * f[0], dphi - h * f[1], W - h * f[2])
            return (up - down) / (2 * h)

        v = value(t, phi, dphi, W)
        d1, d2 = D(h0), D(2 * h0)
        tol = abs(d1 - d2) + 8 * np.finfo(float).eps * max(abs(v), 1e-300) / h0
        ref = loop.ref(t)
        return v, d1, tol, float(np.linalg.norm(ref[0] - phi)), float(np.linalg.norm(ref[1] - dphi))

    return fn


def _signal_norm(controller: Any, robot: Any, setpoint: Any, signal: str) -> Callable[..., float]:
    """||the law's named signal|| at (t, phi, dphi, W), by the law in NumPy.

    Raises:
        OptionError: the law has no signal of that name.
    """
    loop = _NumpyLoop(controller, robot, setpoint)
    n = robot.n
    probe = loop.law(0.0, np.zeros(n), np.zeros(n), controller.initial_weights(n))
    if signal not in probe.signals:
        have = ", ".join(sorted(probe.signals)) or "none"
        raise OptionError("signal", signal, f"is not a signal of {controller.name} (its signals: {have})")

    def norm(t: float, phi: Any, dphi: Any, W: Any) -> float:
        out = loop.law(t, *(np.asarray(a, dtype=float) for a in (phi, dphi, W)))
        return float(np.linalg.norm(np.asarray(out.signals[signal], dtype=float)))

    return norm


def candidate_function(controller: Any, V: Callable[..., Any], robot: Any, setpoint: Any = None, name: str = "") -> Any:
    """:func:`derivative_function` for a candidate written with ``ops``; for one that fails on CasADi symbols (a
    NumPy-only V), the central differences of :func:`_numpy_derivative` with their stated error.  Either returns
    (V, dV/dt, the tolerance below which dV/dt > 0 is not reported, ||e||, ||de||, ...) at (t, phi, dphi, W)."""
    who = name or getattr(V, "__name__", "V")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", FutureWarning)  # CasADi's notice of a NumPy function on its symbols
            return derivative_function(controller, V, robot, setpoint, name)
    except UserModelError as exc:
        if "scalar" in exc.reason:
            raise
    except Exception:  # noqa: S110 - the law itself is NumPy-only: the differences of the NumPy loop instead
        pass
    return _numpy_derivative(controller, V, robot, setpoint, who)


def _certified_sign(fn: Any) -> Callable[[tuple], bool] | None:
    """Whether dV/dt > 0 at a state, decided on arb balls: CasADi's expression evaluated with outward rounding
    at the state's doubles (:mod:`assc_verify.certify.interval`), True only where its enclosure is above 0.

    The double-precision value can be positive where the exact one is not: at a tiny rate the damping torque
    Kd dq is lost when added to G, and the terms left over are the rounding's (the tolerance of
    :data:`ROUNDING` scales with the terms, not with the torques they were rounded against).  None for an
    expression with an operation that has no interval form (the tolerance alone decides then).
    """
    from flint import arb

    from assc_verify.certify.interval import Program, bounds

    try:
        program = Program.of(fn)
    except OptionError:
        return None

    def positive(x: tuple) -> bool:
        t, ph, dph, w = x
        balls = [[arb(float(t))], [arb(float(v)) for v in ph], [arb(float(v)) for v in dph], [arb(float(v)) for v in w]]
        return bounds(program.run(balls)[1][0])[0] > 0

    return positive


def search_decrease(
    controller: Any,
    V: Callable[..., Any],
    robot: Any,
    region: Region,
    *,
    setpoint: Any = None,
    examples: int = 300,
    seed: int = 0,
    name: str = "",
) -> CandidateResult:
    """hypothesis's search of the region for a state where the candidate's exact dV/dt > 0 (module docstring).

    Raises:
        OptionError: a region of another size than the robot; UserModelError: a candidate that fails.
    """
    from hypothesis import HealthCheck, find, settings, target
    from hypothesis import strategies as st
    from hypothesis.control import currently_in_test_context
    from hypothesis.errors import NoSuchExample

    from assc_verify.stability.search import _without_local_constants

    n, nw = robot.n, controller.weight_count(robot.n)
    if len(region.phi_lower) != n:
        raise OptionError("region", region.phi_lower, f"needs {n} joint bounds for {robot.name}")
    fn = candidate_function(controller, V, robot, setpoint, name)
    how = "central differences" if callable(fn) and not hasattr(fn, "n_in") else "exact"
    positive = _certified_sign(fn) if how == "exact" else None
    signal_norm = _signal_norm(controller, robot, setpoint, region.signal) if region.signal else None
    lo, hi = np.asarray(region.phi_lower, dtype=float), np.asarray(region.phi_upper, dtype=float)

    def floats(a: float, b: float) -> Any:
        return st.floats(a, b) if b > a else st.just(a)

    strategy = st.tuples(
        floats(0.0, region.t_max),
        st.tuples(*[floats(float(a), float(b)) for a, b in zip(lo, hi, strict=True)]),
        st.tuples(*[floats(-region.rate, region.rate)] * n),
        st.tuples(*[floats(-region.weight, region.weight)] * nw),
    )

    def evaluate(x: tuple) -> tuple[float, float, float, float, float]:
        t, ph, dph, w = x
        out = fn(t, np.array(ph), np.array(dph), np.array(w))
        return tuple(float(v) for v in out[:5])  # type: ignore[return-value]

    def fails(x: tuple) -> bool:
        v, dv, tol, e, de = evaluate(x)
        if e < region.outside_error or de < region.outside_rate:
            return False
        if signal_norm is not None and signal_norm(*x) < region.outside_signal:
            return False
        if currently_in_test_context():
            target(dv / max(tol, 1e-300), label="dV/dt over its tolerance")
        if not (np.isfinite(dv) and dv > tol):
            return False
        return positive is None or positive(x)

    cfg = settings(max_examples=examples, database=None, deadline=None, suppress_health_check=list(HealthCheck))
    try:
        with _without_local_constants():
            x = find(strategy, fails, settings=cfg, random=random.Random(seed))
    except NoSuchExample:
        return CandidateResult(True, None, examples, controller.name, name or getattr(V, "__name__", "V"), how)
    v, dv, _, e, _ = evaluate(x)
    ce = {"t": x[0], "phi": list(x[1]), "dphi": list(x[2]), "W": list(x[3]), "V": v, "dVdt": dv, "e_norm": e}
    return CandidateResult(False, ce, examples, controller.name, name or getattr(V, "__name__", "V"), how)


@dataclass(frozen=True)
class CertifiedDecrease:
    """The certified branch and bound of a candidate's dV/dt over a region (:func:`certify_decrease`).

    Attributes:
        verdict: ``"decreases"`` (the certified supremum of dV/dt over the region is below 0: dV/dt < 0 at every
            state of it), ``"increases"`` (a state of the region where dV/dt > 0, on arb balls) or
            ``"undecided"`` (the bracket still holds 0 when the box budget ran out; e.g. a region that holds a
            state where dV/dt = 0, which no interval bound can show to be <= 0: exclude it with outside_error,
            outside_rate or outside_signal).
        bound: the bracket of sup dV/dt over the region (:class:`~assc_verify.certify.bnb.BoundResult`;
            ``found`` -inf when no evaluated point lay certainly inside the region).
        coordinates: the state's coordinates the search split, in the order of ``bound.argbest``.
        fixed: the coordinates none of dV/dt and the region's conditions depend on (or of zero width), and the
            value each was fixed at.
        state: where dV/dt > 0 was found (``"increases"``): t, phi, dphi, W and dV/dt; else None.
        controller, candidate: names.
    """

    verdict: str
    bound: Any
    coordinates: tuple[str, ...]
    fixed: dict[str, float]
    state: dict[str, Any] | None
    controller: str
    candidate: str

    def to_dict(self) -> dict[str, Any]:
        def finite(v: float) -> float | None:
            return float(v) if np.isfinite(v) else None

        b = self.bound.to_dict()
        b.update(found=finite(self.bound.found), bound=finite(self.bound.bound), gap=finite(self.bound.gap))
        return {
            "verdict": self.verdict,
            "sup_dVdt": b,
            "coordinates": list(self.coordinates),
            "fixed": self.fixed,
            "state": self.state,
            "controller": self.controller,
            "candidate": self.candidate,
        }


def certify_decrease(
    controller: Any,
    V: Callable[..., Any],
    robot: Any,
    region: Region,
    *,
    setpoint: Any = None,
    max_boxes: int = 8000,
    rtol: float = 0.01,
    progress: bool = False,
    name: str = "",
) -> CertifiedDecrease:
    """The supremum of the candidate's exact dV/dt over the region, bracketed by the interval branch and bound
    of :mod:`assc_verify.certify` (a proof, where the search of :func:`search_decrease` is a search).

    The state x = (t, phi, dphi, W) ranges over the region's box; CasADi's dV/dt (:func:`derivative_function`)
    is enclosed on arb balls over each box (its natural and mean-value forms).  A box on which ||e||, ||de|| or
    the named signal's norm is certainly below the region's radius lies outside the region and is dropped; a
    point counts only where it is certainly inside.  It stops as soon as the sign of sup dV/dt is known (the
    bound below 0, or a point with dV/dt > 0), or at ``rtol``, or after ``max_boxes`` boxes.  Coordinates that
    neither dV/dt nor the region's conditions depend on (t for a set point and a fixed law, say) are fixed, so
    the boxes are cut only where it matters; the branch and bound is practical up to about six coordinates.

    Raises:
        OptionError: a region of another size than the robot, a signal the law does not have, a region with no
            state in it; UserModelError: a candidate or law that does not run on CasADi symbols (NumPy-only:
            its derivative by differences has no enclosure) or a candidate that is not a scalar.
    """
    import casadi as ca

    from assc_verify.certify.bnb import branch_and_bound
    from assc_verify.certify.interval import IntervalFunction, bounds

    n, nw = robot.n, controller.weight_count(robot.n)
    who = name or getattr(V, "__name__", "V")
    if len(region.phi_lower) != n:
        raise OptionError("region", region.phi_lower, f"needs {n} joint bounds for {robot.name}")
    if region.signal:
        _signal_norm(controller, robot, setpoint, region.signal)  # a signal the law does not have, by name
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", FutureWarning)  # CasADi's notice of a NumPy function on its symbols
            fn = derivative_function(controller, V, robot, setpoint, name, region.signal)
    except UserModelError as exc:
        if "scalar" in exc.reason:
            raise
        need = "the certificate needs the candidate and the law written with ops (CasADi symbols)"
        raise UserModelError(who, need, "lyapunov candidate") from exc
    except Exception as exc:  # the law on symbols: whatever it raises is why it cannot be enclosed
        why = "it calls NumPy on them" if isinstance(exc, FutureWarning) else f"{type(exc).__name__}: {exc}"
        raise UserModelError(
            who,
            f"the certificate needs the candidate and the law {controller.name} written with ops (CasADi "
            f"symbols); {why}",
            "lyapunov candidate",
        ) from exc
    names = ["t", *[f"phi{i + 1}" for i in range(n)], *[f"dphi{i + 1}" for i in range(n)]]
    names += [f"W{i + 1}" for i in range(nw)]
    lo = np.concatenate([[0.0], region.phi_lower, np.full(n, -region.rate), np.full(nw, -region.weight)])
    hi = np.concatenate([[region.t_max], region.phi_upper, np.full(n, region.rate), np.full(nw, region.weight)])
    x = ca.SX.sym("x", lo.size)
    _, dV, _, e, de, sig = fn(x[0], x[1 : 1 + n], x[1 + n : 1 + 2 * n], x[1 + 2 * n :])
    radii = [(1, region.outside_error), (2, region.outside_rate), (3, region.outside_signal if region.signal else 0.0)]
    conditions = [(k, r) for k, r in radii if r > 0]
    outs = ca.vertcat(dV, e, de, sig)
    used = [k for k in range(lo.size) if hi[k] > lo[k] and ca.depends_on(outs, x[k])]
    fixed = {names[k]: float(0.5 * (lo[k] + hi[k])) for k in range(lo.size) if k not in used}
    if not used:
        used = [0]  # nothing varies: one coordinate of zero width
        fixed.pop(names[0])
    xs = ca.SX.sym("xs", len(used))
    full = [xs[used.index(k)] if k in used else ca.SX(fixed[names[k]]) for k in range(lo.size)]
    try:
        F = IntervalFunction(ca.Function("dVdt", [xs], [ca.substitute(outs, x, ca.vertcat(*full))]))
    except OptionError as exc:  # an operation without an interval form (a table lookup, as the fuzzy gain's)
        raise OptionError(
            "certify", f"{controller.name} / {who}", f"cannot be enclosed: dV/dt {exc.reason}; the search still applies"
        ) from exc

    def box_bound(a: Array, b: Array) -> float:
        enc = F.enclose([(a, b)])
        if any(enc.upper[0][k] < r for k, r in conditions):
            return -np.inf  # the whole box lies inside an excluded ball
        return float(enc.upper[0][0])

    def point_value(p: Array) -> float:
        from flint import arb

        (out,) = F.program.run([[arb(float(v)) for v in p]])
        if any(bounds(out[k])[0] < r for k, r in conditions):
            return -np.inf  # not certainly inside the region
        return bounds(out[0])[0]  # dV/dt is at least this at p (certified)

    res = branch_and_bound(
        box_bound, point_value, lo[used], hi[used], rtol=rtol, max_boxes=max_boxes, progress=progress,
        label=f"dV/dt of {who}", decide=0.0,
    )  # fmt: skip
    if not np.isfinite(res.bound) and res.bound < 0:
        raise OptionError("region", region, "holds no state outside the stated balls")
    state = None
    if res.found > 0:
        p = dict(zip([names[k] for k in used], res.argbest.tolist(), strict=True))
        vec = [p.get(nm, fixed.get(nm)) for nm in names]
        state = {
            "t": vec[0], "phi": vec[1 : 1 + n], "dphi": vec[1 + n : 1 + 2 * n], "W": vec[1 + 2 * n :],
            "dVdt": res.found,
        }  # fmt: skip
    verdict = "decreases" if res.bound < 0 else ("increases" if res.found > 0 else "undecided")
    return CertifiedDecrease(verdict, res, tuple(names[k] for k in used), fixed, state, controller.name, who)


def rate_plane(
    controller: Any,
    V: Callable[..., Any],
    robot: Any,
    state: dict[str, Any],
    *,
    setpoint: Any = None,
    rate: float = 2.0,
    joints: tuple[int, int] | None = None,
    points: int = 81,
    name: str = "",
) -> dict[str, Any]:
    """dV/dt over a plane of rates at one state: the rates of two joints over [-rate, rate]^2 [rad/s], the other
    rates, the angles, the weights and t as in ``state`` (a counterexample's dict: t, phi, dphi, W).

    Args:
        joints: the two joints (0-based) whose rates vary; default the two with the largest |dphi_i| in the state
            (the first two on a tie), so that the plane holds the state's own rate as nearly as two axes can.
        points: grid points per axis (41 at most for a NumPy-only candidate, whose differences cost more).

    Returns:
        ``joints``, ``axis`` (the grid [rad/s]), ``dVdt`` (points x points, rows the first joint's rate),
        ``state``, ``derivative`` ("exact" or "central differences"), ``candidate`` and ``controller``.

    Raises:
        OptionError: joints out of range or equal, a rate or grid size out of range, a state of the wrong size.
    """
    n = robot.n
    phi, dphi = np.asarray(state["phi"], dtype=float), np.asarray(state["dphi"], dtype=float)
    W = np.asarray(state.get("W", []), dtype=float)
    if phi.shape != (n,) or dphi.shape != (n,):
        raise OptionError("state", state, f"needs {n} angles and {n} rates for {robot.name}")
    if n < 2:
        raise OptionError("robot", robot.name, "has one joint: there is no plane of rates")
    if joints is None:
        order = np.argsort(-np.abs(dphi), kind="stable")
        joints = (int(min(order[:2])), int(max(order[:2])))
    i, j = joints
    if not (0 <= i < n and 0 <= j < n and i != j):
        raise OptionError("joints", joints, f"must name two different joints of 0..{n - 1}")
    if not (np.isfinite(rate) and rate > 0):
        raise OptionError("rate", rate, "must be a finite number > 0 [rad/s]")
    fn = candidate_function(controller, V, robot, setpoint, name)
    exact = hasattr(fn, "n_in")
    if not (2 <= points <= (401 if exact else 41)):
        raise OptionError("points", points, f"must be 2 to {401 if exact else 41} per axis")
    axis = np.linspace(-rate, rate, points)
    A, B = np.meshgrid(axis, axis, indexing="ij")
    rates = np.tile(dphi, (A.size, 1))
    rates[:, i], rates[:, j] = A.ravel(), B.ravel()
    t = float(state.get("t", 0.0))
    if exact:
        m = A.size
        out = fn.map(m)(t, np.tile(phi, (m, 1)).T, rates.T, np.tile(W, (m, 1)).T)
        dV = np.asarray(out[1], dtype=float).reshape(A.shape)
    else:
        dV = np.array([fn(t, phi, r, W)[1] for r in rates], dtype=float).reshape(A.shape)
    return {
        "joints": (i, j),
        "axis": axis,
        "dVdt": dV,
        "state": {"t": t, "phi": phi.tolist(), "dphi": dphi.tolist(), "W": W.tolist()},
        "derivative": "exact" if exact else "central differences",
        "candidate": name or getattr(V, "__name__", "V"),
        "controller": controller.name,
    }
