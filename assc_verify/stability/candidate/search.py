"""The candidate's exact derivative along a closed loop, its NumPy-only differences, and the hypothesis search
for a state where dV/dt > 0 (the package docstring, :mod:`assc_verify.stability.candidate`)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.control.closed_loop import closed_loop
from assc_verify.errors import OptionError, UserModelError

if TYPE_CHECKING:
    from assc_verify.robot import Robot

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
        signal: the law's named signal (one of its ``signals``, e.g. the sliding variable "s"; "" for no such
            condition).
        outside_signal: only states where that signal's norm is >= this.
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
    def of_robot(cls, robot: Robot, **kw: Any) -> Region:
        """The region over the robot's joint limits (a joint without limits over one turn, ``robot.joint_box()``),
        in its dynamics model's coordinates (phi = T q), and ``kw``."""
        lo, hi = robot.angle_map.phi_box(*robot.joint_box())
        return cls(tuple(float(v) for v in lo), tuple(float(v) for v in hi), **kw)

    def balls(self) -> list[tuple[str, float]]:
        """The excluded balls that are set: (the option's name, its radius)."""
        names = ("outside_error", "outside_rate") + (("outside_signal",) if self.signal else ())
        return [(k, float(getattr(self, k))) for k in names if getattr(self, k) > 0]

    def empty(self, excluded_by: dict[str, int] | None = None) -> OptionError:
        """The error that says the region holds no state, naming the option that excludes them: the one that
        excluded most of the states tried (``excluded_by``: option -> count), else the largest ball."""
        balls = self.balls()
        if excluded_by:
            option = max(excluded_by, key=lambda k: excluded_by[k])
        elif balls:
            option = balls[-1][0]
        else:
            option = "region"
        value = getattr(self, option) if option != "region" else (self.phi_lower, self.phi_upper)
        others = ", ".join(f"{k}={r:g}" for k, r in balls if k != option)
        return OptionError(
            option, value, "leaves no state in the region (every state lies inside the excluded ball"
            + (f"s; also {others})" if others else ")")
        )  # fmt: skip

    def check_holds_states(self, n: int) -> None:
        """Refuse a region that cannot hold a state: ``outside_rate`` above the largest ||dphi|| of its rate box,
        rate sqrt(n) [rad/s].

        Raises:
            OptionError: naming ``outside_rate``.
        """
        top = self.rate * math.sqrt(n)
        if self.outside_rate > top:
            raise OptionError(
                "outside_rate", self.outside_rate, f"exceeds the largest ||dphi|| in the region (rate sqrt(n) = "
                f"{top:.4g} rad/s): the region holds no state"
            )  # fmt: skip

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
        """The search's result as ``stability --json`` writes it."""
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
    controller: Any, V: Callable[..., Any], robot: Robot, setpoint: Any = None, name: str = "", signal: str = ""
) -> Any:
    """(V, dV/dt, :data:`ROUNDING` times the sum of dV/dt's terms' magnitudes, ||e||, ||de||, ||signal||) as a
    CasADi function of (t, phi, dphi, W); e = phi_d - phi [rad], de = dphi_d - dphi [rad/s], and the law's named
    signal (0 without one).  A NumPy function called on CasADi's symbols (which CasADi only warns of, with a
    FutureWarning) is an error here: its value is not the expression's.

    Raises:
        UserModelError: the candidate fails on CasADi symbols or is not a scalar; whatever the law raises on
        them, as itself (a NumPy-only law: the FutureWarning).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error", FutureWarning)  # CasADi's notice of a NumPy function on its symbols
        return _derivative_function(controller, V, robot, setpoint, name, signal)


def _derivative_function(
    controller: Any, V: Callable[..., Any], robot: Robot, setpoint: Any, name: str, signal: str
) -> Any:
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
    closed = closed_loop(controller, ops, g, phi, dphi, (phid, dphid, ddphid), W, p)
    out = closed.law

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
    f = closed.rate
    terms = ca.vertcat(ca.jacobian(v, t), ca.jacobian(v, x).T * f)
    dV = ca.sum1(terms)
    tol = ROUNDING * ca.sum1(ca.fabs(terms))
    sig = ca.norm_2(ca.vec(out.signals[signal])) if signal else ca.SX(0)
    norms = [ca.norm_2(phid - phi), ca.norm_2(dphid - dphi), sig]
    return ca.Function("candidate", [t, phi, dphi, W], [v, dV, tol, *norms])


class _NumpyLoop:
    """A law on a robot's model in NumPy: the reference at t (a set point, or the robot's path through its CasADi
    function), the nominal terms, and the law's output at a state."""

    def __init__(self, controller: Any, robot: Robot, setpoint: Any) -> None:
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

    def closed(self, t: float, phi: Array, dphi: Array, W: Array) -> Any:
        """The closed loop at the state (:func:`~assc_verify.control.closed_loop.closed_loop` in NumPy)."""
        return closed_loop(self.controller, self.ops, self.g, phi, dphi, self.ref(t), W, self.p)


def _numpy_derivative(controller: Any, V: Callable[..., Any], robot: Robot, setpoint: Any, who: str) -> Any:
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
        closed = loop.closed(t, phi, dphi, W)
        return dphi, np.asarray(closed.ddphi, dtype=float), np.asarray(closed.law.weight_rate, dtype=float)[: W.size]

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


def signal_norm_function(controller: Any, robot: Robot, setpoint: Any, signal: str) -> Callable[..., float]:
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


def candidate_function(
    controller: Any, V: Callable[..., Any], robot: Robot, setpoint: Any = None, name: str = ""
) -> Any:
    """:func:`derivative_function` for a candidate written with ``ops``; for one that fails on CasADi symbols (a
    NumPy-only V), the central differences of :func:`_numpy_derivative` with their stated error.  Either returns
    (V, dV/dt, the tolerance below which dV/dt > 0 is not reported, ||e||, ||de||, ...) at (t, phi, dphi, W)."""
    who = name or getattr(V, "__name__", "V")
    try:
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

    from assc_verify.certify.operations import bounds
    from assc_verify.certify.program import Program

    try:
        program = Program.of(fn)
    except OptionError:
        return None

    def positive(x: tuple) -> bool:
        t, ph, dph, w = x
        balls = [[arb(float(t))], [arb(float(v)) for v in ph], [arb(float(v)) for v in dph], [arb(float(v)) for v in w]]
        return bounds(program.run(balls)[1][0])[0] > 0

    return positive


def non_finite_error(case: tuple, who: str, law: str) -> UserModelError:
    """The error for a state of the region where V or dV/dt is not a finite number: V's fault where V is not,
    else the closed loop's (the law's command or the model's terms)."""
    (t, ph, dph, w), v, dv = case
    at = f"t = {t:.4g} s, phi = {[round(a, 4) for a in ph]}, dphi = {[round(a, 4) for a in dph]}"
    if not np.isfinite(v):
        return UserModelError(who, f"V is {v} at {at}: a candidate must be a finite number", "lyapunov candidate")
    return UserModelError(
        who,
        f"dV/dt along {law} is {dv} at {at} (V = {v:.4g}): the law or the model gives a non-finite value there",
        "lyapunov candidate",
    )


def search_decrease(
    controller: Any,
    V: Callable[..., Any],
    robot: Robot,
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
    from hypothesis import strategies as st
    from hypothesis import target
    from hypothesis.control import currently_in_test_context

    from assc_verify.stability.search import search_states

    n, nw = robot.n, controller.weight_count(robot.n)
    if len(region.phi_lower) != n:
        raise OptionError("region", region.phi_lower, f"needs {n} joint bounds for {robot.name}")
    region.check_holds_states(n)
    who = name or getattr(V, "__name__", "V")
    fn = candidate_function(controller, V, robot, setpoint, name)
    how = "central differences" if callable(fn) and not hasattr(fn, "n_in") else "exact"
    positive = _certified_sign(fn) if how == "exact" else None
    signal_norm = signal_norm_function(controller, robot, setpoint, region.signal) if region.signal else None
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

    excluded: dict[str, int] = {}
    inside: list[int] = [0]
    not_finite: list[tuple] = []

    def fails(x: tuple) -> bool:
        v, dv, tol, e, de = evaluate(x)
        for option, value, radius in (
            ("outside_error", e, region.outside_error),
            ("outside_rate", de, region.outside_rate),
        ):
            if value < radius:
                excluded[option] = excluded.get(option, 0) + 1
                return False
        if signal_norm is not None and signal_norm(*x) < region.outside_signal:
            excluded["outside_signal"] = excluded.get("outside_signal", 0) + 1
            return False
        inside[0] += 1
        if not (np.isfinite(v) and np.isfinite(dv)):
            not_finite.append((x, v, dv))
            return False
        if currently_in_test_context():
            target(dv / max(tol, 1e-300), label="dV/dt over its tolerance")
        if not (np.isfinite(dv) and dv > tol):
            return False
        return positive is None or positive(x)

    x = search_states(strategy, fails, examples=examples, seed=seed)
    if x is None:
        if not_finite:  # a decrease shown by no number is no verdict: the candidate's or the law's fault
            raise non_finite_error(not_finite[0], who, controller.name)
        if inside[0] == 0:  # nor is one over a region without states
            raise region.empty(excluded)
        return CandidateResult(True, None, examples, controller.name, who, how)
    v, dv, _, e, _ = evaluate(x)
    ce = {"t": x[0], "phi": list(x[1]), "dphi": list(x[2]), "W": list(x[3]), "V": v, "dVdt": dv, "e_norm": e}
    return CandidateResult(False, ce, examples, controller.name, name or getattr(V, "__name__", "V"), how)
