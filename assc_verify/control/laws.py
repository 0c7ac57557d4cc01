"""Control laws: ASSC (the paper's), ASC (Liu 2017, the paper's comparison) and baselines.

Every law is a :class:`Controller` with one method, :meth:`Controller.law`,
written once against :mod:`assc_verify.control.ops` so that NumPy (reference
engine) and CasADi (compiled fast engine) evaluate the same expressions.  All
laws work in the paper's absolute angles phi and return tau_phi [N m]; the
adaptive ones also return the weight derivative dW (flattened column-major).

Registry: :data:`CONTROLLERS` maps ``assc``, ``asc``, ``ctc``, ``pdg``,
``smc`` to their classes.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar, NamedTuple

import numpy as np
from numpy.typing import NDArray

from assc_verify.control.fuzzy import FuzzyGain
from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle

Array = NDArray[np.float64]
CENTRES = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
"""RBF centres c_j (paper Sec. 3.1), broadcast over the input: centre j is c_j times a vector of ones."""


ADAPTIVE_SIGNALS = ("s", "beta", "psi_hat", "z", "dz")
"""The signals the adaptive laws (ASSC, ASC) return: s, the switching gain, psi_hat, z and dz."""


def rbf(ops: Any, x: Any, centres: Any, width: Any) -> Any:
    """Gaussian activations, eq. (6): phi_j = exp(-||x - c_j 1||^2 / b^2), (m,) in (0, 1].

    With broadcast centres, ||x - c_j 1||^2 = x.x - 2 c_j sum(x) + n c_j^2 for an n-vector x.
    """
    c = ops.const(centres)
    n = len(x) if hasattr(x, "__len__") else x.shape[0]
    d2 = ops.dot(x, x) - 2.0 * c * ops.total(x) + n * c * c
    return ops.exp(-ops.clip(d2, 0.0, np.inf) / (width * width))


class LawOutput(NamedTuple):
    """What a control law returns at one state (a tuple, so ``tau, dW, signals = law(...)`` unpacks it).

    Attributes:
        command: the torque tau_phi [N m], (n,).
        weight_rate: dW_hat/dt, flattened column-major, (weight_count(n),) (the weights unchanged for fixed laws).
        signals: named intermediate signals (``s``, ``beta``, ``psi_hat``, ``z``, ``dz`` where the law has them).
    """

    command: Any
    weight_rate: Any
    signals: dict[str, Any]


def psi(mv: Any, M: Any, C: Any, G: Any, F: Any, dphid: Any, ddphid: Any, z: Any, dz: Any, L2: Any) -> Any:
    """The lumped unknown dynamics of eq. (4): psi = M (ddphi_d + L2 dz) + C (dphi_d + L2 z) + G + F [N m].

    ``mv`` is the matrix-vector product of the backend (``ca.mtimes`` for one CasADi state,
    a batched einsum for NumPy arrays of N states), so the same formula serves the exact
    Lyapunov derivative and the metrics of logged runs.
    """
    return mv(M, ddphid + L2 * dz) + mv(C, dphid + L2 * z) + G + F


def _sync(ops: Any, e: Any) -> Any:
    """ebar = [e1 - e2, e2 - e3, ..., en - e1] (Sec. 2.2)."""
    return e - ops.roll(e)


@dataclass(frozen=True)
class ASSCGains:
    """ASSC gains (paper Sec. 3.1; diagonal matrices as their common diagonal value)."""

    L1: float = param_field(1.0, "1", "paper", "Sec. 3.1", "Lambda_1 = L1 I, synchronisation weight, eq. (2)")
    L2: float = param_field(5.0, "1/s", "paper", "Sec. 3.1", "Lambda_2 = L2 I, sliding surface, eq. (3)")
    K: float = param_field(
        25.0,
        "N m s/rad",
        "paper",
        "Sec. 3.1",
        "K = K I, eq. (9)",
        what_if=Plausible(5.0, 100.0, "log", "a fifth to four times the stated gain"),
    )
    k: float = param_field(0.01, "1", "paper", "Sec. 3.1", "sigma-modification gain k of eq. (11)")
    K1: float = param_field(1.0, "s/rad", "paper", "Sec. 3.1", "fuzzy pre-gain on ||s||")
    K2: float = param_field(
        0.5,
        "N m",
        "paper",
        "Sec. 3.1",
        "fuzzy post-gain on beta",
        what_if=Plausible(0.1, 2.0, "log", "the range of ASC's switching gain beta0"),
    )
    b: float = param_field(10.0, "1", "paper", "Sec. 3.1", "RBF width b_j")
    F: float = param_field(
        10.0,
        "1",
        "assumed",
        "not given; docs/assumptions.md#assc-gains-and-the-rbf-network",
        "adaptation gain F = F I of eq. (11)",
        plausible=Plausible(1.0, 100.0, "log", "Liu (2017)'s RBF examples use gains of this order"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


@dataclass(frozen=True)
class ASCGains:
    """ASC gains: "chosen similarly to ASSC" (Sec. 3.1), beta0 = K2 (docs/assumptions.md, "ASC")."""

    L2: float = param_field(5.0, "1/s", "paper", "Sec. 3.1, as ASSC", "sliding surface s = de + L2 e")
    K: float = param_field(25.0, "N m s/rad", "paper", "Sec. 3.1, as ASSC", "K = K I")
    k: float = param_field(0.01, "1", "paper", "Sec. 3.1, as ASSC", "sigma-modification gain")
    b: float = param_field(10.0, "1", "paper", "Sec. 3.1, as ASSC", "RBF width")
    F: float = param_field(
        10.0,
        "1",
        "assumed",
        "as ASSC; docs/assumptions.md#asc",
        "adaptation gain",
        plausible=Plausible(1.0, 100.0, "log", "as ASSC's F"),
    )
    beta0: float = param_field(
        0.5,
        "N m",
        "assumed",
        "= K2; docs/assumptions.md#asc",
        "constant switching gain",
        plausible=Plausible(0.1, 2.0, "log", "a fifth of the per-joint disturbance bound to four times it"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


@dataclass(frozen=True)
class CTCGains:
    """Computed torque with the nominal (pre-load-change) model: critically damped, omega_n = 10 rad/s."""

    Kp: float = param_field(
        100.0,
        "1/s^2",
        "assumed",
        "omega_n^2; docs/assumptions.md#baselines",
        "position gain",
        plausible=Plausible(4.0, 400.0, "log", "omega_n from 2 to 20 rad/s"),
    )
    Kd: float = param_field(
        20.0,
        "1/s",
        "assumed",
        "2 omega_n; docs/assumptions.md#baselines",
        "velocity gain",
        plausible=Plausible(4.0, 40.0, "log", "2 omega_n for omega_n from 2 to 20 rad/s"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


@dataclass(frozen=True)
class PDGGains:
    """PD plus gravity compensation (nominal G)."""

    Kp: float = param_field(
        5.0,
        "N m/rad",
        "assumed",
        "docs/assumptions.md#baselines",
        "position gain",
        plausible=Plausible(1.0, 25.0, "log", "a baseline; up to the sliding controllers' K"),
    )
    Kd: float = param_field(
        1.0,
        "N m s/rad",
        "assumed",
        "docs/assumptions.md#baselines",
        "velocity gain",
        plausible=Plausible(0.2, 5.0, "log", "a baseline; around critical damping of the link inertias"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


@dataclass(frozen=True)
class SMCGains:
    """Boundary-layer sliding mode (Slotine-Li form) with the nominal model."""

    L2: float = param_field(
        5.0,
        "1/s",
        "assumed",
        "as ASSC; docs/assumptions.md#baselines",
        "sliding surface s = de + L2 e",
        plausible=Plausible(2.0, 10.0, "log", "around ASSC's"),
    )
    K: float = param_field(
        25.0,
        "N m s/rad",
        "assumed",
        "as ASSC; docs/assumptions.md#baselines",
        "linear gain",
        plausible=Plausible(10.0, 50.0, "log", "around ASSC's"),
    )
    eta: float = param_field(
        1.0,
        "N m",
        "assumed",
        "> ||tau_d|| bound 0.87; docs/assumptions.md#baselines",
        "switching gain",
        plausible=Plausible(0.9, 2.0, "log", "above the disturbance bound 0.87 N m"),
    )
    phi_b: float = param_field(
        0.05,
        "rad/s",
        "assumed",
        "docs/assumptions.md#baselines",
        "boundary-layer width",
        plausible=Plausible(0.01, 0.2, "log", "a thin to a wide boundary layer"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


_BUILT: list[set[str]] = []


@contextlib.contextmanager
def laws_built() -> Iterator[set[str]]:
    """The names of the law classes constructed (any :class:`Controller` subclass's ``__post_init__``) while the
    block runs: what the report's stored results record of the laws a job ran
    (:mod:`assc_verify.claims.stored`)."""
    seen: set[str] = set()
    _BUILT.append(seen)
    try:
        yield seen
    finally:
        _BUILT.remove(seen)


@dataclass(frozen=True)
class Controller:
    """Base class.  Subclasses set ``name``, ``weights_per_joint`` (their network's size), ``gains`` and :meth:`law`.

    Attributes:
        gains: the controller's gain bundle (frozen dataclass with provenance).
        fuzzy: the fuzzy gain (ASSC only).
    """

    name: ClassVar[str] = ""
    weights_per_joint: ClassVar[int] = 0
    """Adaptive weights per joint (the RBF network's centres; 0 for a fixed law)."""
    description: ClassVar[str] = ""
    signals: ClassVar[tuple[str, ...]] = ()
    """The named signals of :meth:`law` that the engines log (``SimulationResult.signals``)."""
    surface_gain_field: ClassVar[str | None] = None
    """The gain field that is Lambda_2 of the law's sliding surface s = de + Lambda_2 z (eq. 3), if it has one."""
    gains: Any = None
    fuzzy: FuzzyGain = field(default_factory=FuzzyGain)

    def __post_init__(self) -> None:
        for seen in _BUILT:
            seen.add(type(self).__name__)
        default = type(self).__dataclass_fields__["gains"].default_factory  # type: ignore[misc]
        expected = type(default()) if callable(default) else type(None)
        if not isinstance(self.gains, expected):
            from assc_verify.errors import ArgumentTypeError

            raise ArgumentTypeError("gains", self.gains, f"{expected.__name__} for {type(self).__name__}")
        if not isinstance(self.fuzzy, FuzzyGain):
            from assc_verify.errors import ArgumentTypeError

            raise ArgumentTypeError("fuzzy", self.fuzzy, "a FuzzyGain")

    @property
    def surface_gain(self) -> float | None:
        """Lambda_2 of the law's sliding surface [1/s] (its own gains), or None for a law without one; psi of
        eq. (4) and the approximation error are computed with it."""
        field_name = self.surface_gain_field
        return None if field_name is None else float(getattr(self.gains, field_name))

    def gain_vector(self) -> Array:
        """The gains as a vector, in field order (the fast engine's input)."""
        return np.array([getattr(self.gains, f.name) for f in dataclasses.fields(self.gains)], dtype=float)

    def gain_values(self, values: Any) -> Any:
        """The controller's gain bundle holding ``values`` in field order (NumPy floats or CasADi symbols), read
        by attribute as the laws read it (``g.L2``): an instance of the gains class built without its checks,
        which symbols could not pass."""
        cls = type(self.gains)
        view = object.__new__(cls)
        for i, f in enumerate(dataclasses.fields(cls)):
            object.__setattr__(view, f.name, values[i])
        return view

    @property
    def adaptive(self) -> bool:
        """Whether the law adapts weights (an RBF network)."""
        return self.weights_per_joint > 0

    def weight_count(self, n: int) -> int:
        """Adaptive weights for n joints: the network's weights per joint times n."""
        return self.weights_per_joint * n

    def initial_weights(self, n: int) -> Array:
        """W_hat(0) = 0 (paper Sec. 3.1), flattened, for n joints."""
        return np.zeros(self.weight_count(n))

    def law(
        self, ops: Any, g: Any, phi: Any, dphi: Any, ref: tuple[Any, Any, Any], W: Any, p_nominal: Any
    ) -> LawOutput:
        """The command, the weight derivative and the named signals at one state, for n = len(phi) joints.

        ``ops`` is the backend (:mod:`assc_verify.control.ops`); it also carries the nominal dynamics
        model the model-based laws use (``ops.model``).  ``g`` is the gain bundle, read by attribute
        (:meth:`gain_values`: numbers, or the compiled loops' symbols).
        """
        raise NotImplementedError


@dataclass(frozen=True)
class ASSC(Controller):
    """Adaptive synchronous sliding control, eqs. (2), (3), (7), (9), (11), with the fuzzy beta."""

    name: ClassVar[str] = "assc"
    signals: ClassVar[tuple[str, ...]] = ADAPTIVE_SIGNALS
    surface_gain_field: ClassVar[str | None] = "L2"
    weights_per_joint: ClassVar[int] = len(CENTRES)
    description: ClassVar[str] = "adaptive synchronous sliding control (the paper's)"
    gains: ASSCGains = field(default_factory=ASSCGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        phid, dphid, ddphid = ref
        e, de = phid - phi, dphid - dphi
        z = e + g.L1 * _sync(ops, e)  # eq. (2)
        dz = de + g.L1 * _sync(ops, de)
        s = de + g.L2 * z  # eq. (3)
        x = ops.cat([z, dz, phid, dphid, ddphid])
        h = rbf(ops, x, CENTRES, g.b)
        Wm = ops.reshape(W, (len(CENTRES), phi.shape[0]))
        psi_hat = ops.mtv(Wm, h)  # eq. (7)
        s_norm = ops.sqrt(ops.dot(s, s))
        beta = ops.fuzzy(self.fuzzy, s_norm, g.K1, g.K2)
        tau = psi_hat + g.K * s + beta * ops.sign(s)  # eq. (9)
        dW = g.F * ops.outer(h, s) - g.k * g.F * s_norm * Wm  # eq. (11)
        return LawOutput(tau, ops.flat(dW), {"s": s, "beta": beta, "psi_hat": psi_hat, "z": z, "dz": dz})


@dataclass(frozen=True)
class ASC(Controller):
    """Adaptive sliding control of Liu 2017: one RBF network per joint, constant switching gain."""

    name: ClassVar[str] = "asc"
    signals: ClassVar[tuple[str, ...]] = ADAPTIVE_SIGNALS
    surface_gain_field: ClassVar[str | None] = "L2"
    weights_per_joint: ClassVar[int] = len(CENTRES)
    description: ClassVar[str] = "adaptive sliding control (Liu 2017, the paper's comparison)"
    gains: ASCGains = field(default_factory=ASCGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        phid, dphid, ddphid = ref
        e, de = phid - phi, dphid - dphi
        s = de + g.L2 * e
        s_norm = ops.sqrt(ops.dot(s, s))
        n = phi.shape[0]
        Wm = ops.reshape(W, (len(CENTRES), n))
        f_hat, cols = [], []
        for i in range(n):
            h = rbf(ops, ops.cat([e[i], de[i], phid[i], dphid[i], ddphid[i]]), CENTRES, g.b)
            wi = Wm[:, i]
            f_hat.append(ops.dot(wi, h))
            cols.append(g.F * h * s[i] - g.k * g.F * s_norm * wi)
        psi_hat = ops.cat(f_hat)
        tau = psi_hat + g.K * s + g.beta0 * ops.sign(s)
        return LawOutput(tau, ops.cat(cols), {"s": s, "beta": g.beta0, "psi_hat": psi_hat, "z": e, "dz": de})


@dataclass(frozen=True)
class CTC(Controller):
    """Computed torque: tau = M (ddphid + Kd de + Kp e) + C dphi + G + F, nominal model."""

    name: ClassVar[str] = "ctc"
    description: ClassVar[str] = "computed torque with the exact nominal model"
    gains: CTCGains = field(default_factory=CTCGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        phid, dphid, ddphid = ref
        e, de = phid - phi, dphid - dphi
        M, C, G, F = ops.model(phi, dphi, p_nominal)
        tau = ops.mv(M, ddphid + g.Kd * de + g.Kp * e) + ops.mv(C, dphi) + G + F
        return LawOutput(tau, W, {})


@dataclass(frozen=True)
class PDG(Controller):
    """PD plus gravity compensation: tau = Kp e + Kd de + G(phi)."""

    name: ClassVar[str] = "pdg"
    description: ClassVar[str] = "PD plus gravity compensation"
    gains: PDGGains = field(default_factory=PDGGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        phid, dphid, _ = ref
        e, de = phid - phi, dphid - dphi
        _, _, G, _ = ops.model(phi, dphi, p_nominal)
        return LawOutput(g.Kp * e + g.Kd * de + G, W, {})


@dataclass(frozen=True)
class SMC(Controller):
    """Boundary-layer sliding mode: tau = M a_r + C v_r + G + F + K s + eta sat(s / phi_b)."""

    name: ClassVar[str] = "smc"
    signals: ClassVar[tuple[str, ...]] = ("s",)
    surface_gain_field: ClassVar[str | None] = "L2"
    description: ClassVar[str] = "boundary-layer sliding mode with the nominal model"
    gains: SMCGains = field(default_factory=SMCGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        phid, dphid, ddphid = ref
        e, de = phid - phi, dphid - dphi
        s = de + g.L2 * e
        M, C, G, F = ops.model(phi, dphi, p_nominal)
        tau = ops.mv(M, ddphid + g.L2 * de) + ops.mv(C, dphid + g.L2 * e) + G + F
        tau = tau + g.K * s + g.eta * ops.clip(s / g.phi_b, -1.0, 1.0)
        return LawOutput(tau, W, {"s": s})


CONTROLLERS: dict[str, type[Controller]] = {}
"""Controller name -> class: every law, the built-in ones (registered below) and a user's
(:func:`register_controller`, :func:`assc_verify.control.user.load_controller`)."""


def register_controller(cls: type[Controller], *, replace: bool = False) -> type[Controller]:
    """Register a law under its ``name``, the one way any law, built-in or not, becomes known by name.

    Args:
        cls: a :class:`Controller` subclass with a ``name`` and its own :meth:`Controller.law`.
        replace: allow a name already taken by another class (a user's law loaded again).

    Raises:
        OptionError: not a law, no name, a law without its own ``law``, or a name another law has.
    """
    from assc_verify.errors import OptionError

    if not (isinstance(cls, type) and issubclass(cls, Controller)) or cls is Controller:
        raise OptionError("controller", getattr(cls, "__name__", cls), "must be a Controller subclass")
    name = cls.name
    if not isinstance(name, str) or not name.isidentifier():
        raise OptionError("controller", cls.__name__, f"needs a name that is an identifier; got {name!r}")
    if cls.law is Controller.law:
        raise OptionError("controller", name, "defines no law(ops, g, phi, dphi, ref, W, p_nominal)")
    known = CONTROLLERS.get(name)
    if known is not None and known is not cls and not replace:
        raise OptionError("controller", name, f"is already the name of {known.__module__}.{known.__qualname__}")
    CONTROLLERS[name] = cls
    return cls


for _law in (ASSC, ASC, CTC, PDG, SMC):
    register_controller(_law)

BUILT_IN: tuple[str, ...] = tuple(CONTROLLERS)
"""The library's own laws (the paper's two and the three baselines), in the report's order: what the report
compares, whatever a user has registered beside them in the same process."""


def make_controller(name: str, **kwargs: Any) -> Controller:
    """The controller registered under ``name`` (see :data:`CONTROLLERS`).

    Raises:
        OptionError: unknown name.
    """
    from assc_verify.errors import OptionError

    if not isinstance(name, str) or name not in CONTROLLERS:
        raise OptionError("controller", name, f"unknown; choose one of {', '.join(CONTROLLERS)}")
    return CONTROLLERS[name](**kwargs)


for _rank, (_name, _gains) in enumerate(
    (("assc", ASSCGains), ("asc", ASCGains), ("ctc", CTCGains), ("pdg", PDGGains), ("smc", SMCGains))
):
    register_bundle(_name, _gains, f"gains {_name}", rank=50 + _rank)
