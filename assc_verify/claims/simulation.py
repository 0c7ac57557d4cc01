"""The simulation claims of Sec. 3.1 (Figs. 6-13): ASSC and ASC on the paper's scenario.

:func:`evidence` runs ASSC and ASC with the values of an :class:`~assc_verify.claims.assumptions.Inputs` and
measures what the six claims' rules read (a :class:`SimulationEvidence`); :func:`measure` does the same and
keeps the runs and the report's extra checks.  Each claim is declared below with its rule.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from assc_verify.claims.assumptions import Inputs
from assc_verify.claims.core import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part, seed_interval, significant
from assc_verify.claims.rules import ClaimRules
from assc_verify.spread import seed_means


@dataclass(frozen=True)
class ControllerStats:
    """Means over the disturbance seeds of one controller's runs.

    Attributes:
        rms: RMS ||e|| over the run [rad].
        max_after: max ||e|| after the convergence time [rad].
        tv: total variation of the torque [N m/s].
        hf: torque energy above the chattering cutoff [(N m)^2].
        wall_s: wall time of the seeded runs [s].
        per_seed: (rms, max_after, tv, hf) of each seed's run, in the seeds' order (the same seeds for both
            controllers), for the margins' intervals over the seeds.
    """

    rms: float
    max_after: float
    tv: float
    hf: float
    wall_s: float
    per_seed: tuple[tuple[float, float, float, float], ...] = ()

    def means(self, idx: Any) -> tuple[Any, Any, Any, Any]:
        """(rms, max_after, tv, hf) averaged over the seeds ``idx``: indices into ``per_seed`` (repeats allowed),
        one row of them per resample; each mean has the shape of ``idx`` without its last axis."""
        m = seed_means(self.per_seed, idx)
        return m[..., 0], m[..., 1], m[..., 2], m[..., 3]


@dataclass(frozen=True)
class Pair:
    """One number for ASSC and one for ASC."""

    assc: float
    asc: float


@dataclass(frozen=True)
class LoadPeaks:
    """ASSC's max ||e|| in the 10 s before the load change and in the 20 s after it [rad]: means over the
    disturbance seeds, and each seed's (before, after) in the seeds' order."""

    before: float
    after: float
    per_seed: tuple[tuple[float, float], ...] = ()

    def means(self, idx: Any) -> tuple[Any, Any]:
        """(before, after) averaged over the seeds ``idx`` (as :meth:`ControllerStats.means`)."""
        m = seed_means(self.per_seed, idx)
        return m[..., 0], m[..., 1]


@dataclass(frozen=True)
class SimulationEvidence:
    """What the simulation claims' rules read.

    Attributes:
        weights_settle: time from which ||W_hat - mean W_hat||_F stays within ``weights_band`` of ||mean W_hat||_F
            (mean over the 10 s before the load change), inf if never [s].
        weights_deviation: the largest such deviation after the convergence time (a share).
        weights_band: the band of the rule (``rules.weights_band``).
        approx_min, approx_median: min and median of ||psi - psi_hat|| after the convergence time [N m].
        assc, asc: the seeded runs' means.
        n_seeds: how many disturbance seeds.
        assc_better_after_fraction: share of the seeds where ASSC's max error after convergence is smaller.
        settle: time after which ||e|| stays below ``settle_threshold`` (the scenario's seed) [s].
        settle_threshold: the rule's threshold [rad].
        load: ASSC's error peaks around the load change (means over the disturbance seeds).
        convergence_time: the scenario's convergence time [s].
        cutoff: the chattering cutoff frequency [Hz].
        weights_settle_no_disturbance, weights_deviation_no_disturbance: the same without the disturbance
            (only with the report's extras).
        asc_max_after_by_step: ASC's max error after convergence by RK4 step [s -> rad] (only with extras).
    """

    weights_settle: float
    weights_deviation: float
    weights_band: float
    approx_min: float
    approx_median: float
    assc: ControllerStats
    asc: ControllerStats
    n_seeds: int
    assc_better_after_fraction: float
    settle: Pair
    settle_threshold: float
    load: LoadPeaks
    convergence_time: float
    cutoff: float
    weights_settle_no_disturbance: float | None = None
    weights_deviation_no_disturbance: float | None = None
    asc_max_after_by_step: Mapping[str, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The numbers as JSON-ready dicts (the extras only where measured)."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


@dataclass
class SimulationStudy:
    """What :func:`measure` measured: the claims' Evidence, and for the report the runs and checks.

    Attributes:
        evidence: the numbers the claims' rules read.
        runs: controller name -> :class:`~assc_verify.simulation.run.Run` on the scenario's own seed.
        per_seed: controller name -> one summary per disturbance seed.
        approximation: ||psi - psi_hat|| of ASSC's run along its log [N m].
        engine_check, step_study: the engine cross-check and step-size study (with ``extras``).
        paths: ASSC's and ASC's wrist point and its reference along the run [m] (with ``extras``).
        headline: the metrics the step-size study compares.
    """

    evidence: SimulationEvidence
    runs: dict[str, Any]
    per_seed: dict[str, list[dict[str, Any]]]
    approximation: np.ndarray
    engine_check: dict[str, Any] = field(default_factory=dict)
    step_study: dict[str, Any] = field(default_factory=dict)
    paths: dict[str, Any] = field(default_factory=dict)
    headline: tuple[str, ...] = ()
    gain_study: dict[str, Any] = field(default_factory=dict)
    """With ``extras``: ``rho`` (:func:`gain_scale`) and ``runs``: ASSC and ASC with K, K2 and beta0 times rho
    (label -> Run) on the scenario's seed."""


def gain_scale(robot: Any, K: float, step: float) -> float:
    """rho = lambda_min(M(home)) / (K h): the factor that brings K h / lambda_min(M) to 1 at the step h [s] (a
    third of RK4's real-axis stability limit for the lightest mode at the home pose).  The paper's K = K I acts on
    every joint alike, so the lightest joint (a wrist) caps it.

    Raises:
        StructureError: M is singular at the home pose (a joint that moves no mass), naming the joint.
    """
    M = robot.rigid_body.mass_matrix(robot.home)
    w, v = np.linalg.eigh(M)
    if not w[0] > 1e-12 * max(float(w[-1]), 1e-300):  # a joint that moves no mass: no gain is stable for it
        from assc_verify.errors import StructureError

        j = int(np.argmax(np.abs(v[:, 0])))
        raise StructureError(
            robot.source, f"M is singular at the home pose (lambda_min = {w[0]:.3g} kg m^2): joint "
            f"{robot.joint_names[j]} moves no mass (the links past it have zero mass and inertia); lock it or give "
            "its link an inertia"
        )  # fmt: skip
    return float(w[0]) / (K * step)


def scaled(controller: Any, rho: float) -> Any:
    """The controller with K, K2 and beta0 (where it has them) times rho; every other gain the paper's."""
    g = controller.gains
    kw = {k: getattr(g, k) * rho for k in ("K", "K2", "beta0") if hasattr(g, k)}
    return dataclasses.replace(controller, gains=dataclasses.replace(g, **kw))


def shortened(sc: Any, duration: float | None) -> Any:
    """The paper's scenario over ``duration`` [s] (None: as it is): the load change at 30 s (at half the run in
    a shorter one), errors measured from 10 s (from half the run)."""
    if duration is None:
        return sc
    load = sc.load_time if duration > sc.load_time else duration / 2
    return dataclasses.replace(
        sc, duration=float(duration), load_time=load, convergence_time=min(sc.convergence_time, duration / 2)
    )


def _finite_or_inf(x: float | None) -> float:
    """A metric a divergent run could not give counts as infinitely bad."""
    return float("inf") if x is None or not np.isfinite(x) else float(x)


def _nan_if_none(x: float | None) -> float:
    """A window the run does not cover has no peak."""
    return float("nan") if x is None else float(x)


def _weight_settle(run: Any, sc: Any, band: float) -> tuple[float, float]:
    """Settling time into ``band`` of the mean of W over the 10 s before the load change, and the largest deviation."""
    from assc_verify.simulation.metrics import settling_time

    t = run.result.t
    pre = t < sc.load_time
    ref = pre & (t >= sc.load_time - 10.0)
    Wbar = run.result.W[ref].mean(axis=0)
    dev = np.linalg.norm(run.result.W[pre] - Wbar, axis=1) / max(np.linalg.norm(Wbar), 1e-300)
    late = t[pre] >= sc.convergence_time
    return settling_time(t[pre], dev, band), float(dev[late].max()) if late.any() else float("nan")


def _stats(rows: list[dict[str, Any]], wall: float) -> ControllerStats:
    seeds = tuple(
        (
            _finite_or_inf(r["rms_error"]),
            _finite_or_inf(r["max_error_after_convergence"]),
            _finite_or_inf(r["chattering_tv"]),
            _finite_or_inf(r["hf"]),
        )
        for r in rows
    )
    m = np.mean(np.asarray(seeds, dtype=float), axis=0)
    return ControllerStats(
        rms=float(m[0]), max_after=float(m[1]), tv=float(m[2]), hf=float(m[3]), wall_s=wall, per_seed=seeds
    )


def measure(
    inputs: Inputs | None = None,
    robot: Any = None,
    *,
    seed: int = 0,
    seeds: Sequence[int] = range(4),
    extras: bool = False,
    workers: int | None = 1,
    controllers: Sequence[str] = ("assc", "asc"),
    duration: float | None = None,
) -> SimulationStudy:
    """Run and measure the paper's scenario for the simulation claims.

    Args:
        inputs: the assumed values (default: every default).
        robot: the robot the claims are asked of (its own closed loop along its own task, the paper's scenario
            and gains); None: the robot the inputs describe (the paper's, with the inputs' kappas).
        seed: the disturbance seed of the single runs (settling, weights, approximation).
        seeds: the disturbance seeds whose runs are averaged for tracking, chattering and the load change.
        extras: also run what only the report's text uses: ASSC without disturbance, ASC at half and a
            quarter of the step, the engine cross-check and the step-size study.
        workers: processes for the seeded runs (1: in this process, as a sweep's task does).
        controllers: also run these on the scenario's seed (the report's comparison table runs all).
        duration: the scenario over this many seconds (:func:`shortened`; None: the paper's 50 s).
    """
    from assc_verify._check import seed_list
    from assc_verify.errors import OptionError
    from assc_verify.simulation.metrics import approximation_error, settling_time

    if robot is not None and any(k.startswith("model.") for k in (inputs.values if inputs else {})):
        raise OptionError("robot", robot.name, "has its own model: the inputs' kappas are the paper's robot's")
    seeds = seed_list(seeds)
    from assc_verify.simulation.metrics import wrist_paths
    from assc_verify.simulation.run import HEADLINE, batch, compare_engines, simulate, step_study

    inputs = inputs or Inputs()
    rules = inputs.rules()
    plant = inputs.robot() if robot is None else robot
    sc = shortened(inputs.scenario(seed=seed), duration)
    ctrl = {name: inputs.controller(name) for name in dict.fromkeys(("assc", "asc", *controllers))}
    rho = gain_scale(plant, ctrl["assc"].gains.K, sc.step)  # first: a joint that moves no mass is named here
    runs = {name: simulate(c, sc, robot=plant) for name, c in ctrl.items()}
    a, b = runs["assc"], runs["asc"]
    stats: dict[str, ControllerStats] = {}
    per_seed: dict[str, list[dict[str, Any]]] = {}
    for name in ("assc", "asc"):
        rows, wall = batch(ctrl[name], sc, seeds=seeds, workers=workers, robot=plant)
        per_seed[name], stats[name] = rows, _stats(rows, wall)
    better_after = float(
        np.mean(
            [
                _finite_or_inf(x["max_error_after_convergence"]) < _finite_or_inf(y["max_error_after_convergence"])
                for x, y in zip(per_seed["assc"], per_seed["asc"], strict=True)
            ]
        )
    )
    t = a.result.t
    weights_settle, weights_dev = _weight_settle(a, sc, rules.weights_band)
    err = approximation_error(a.result, ctrl["assc"].gains.L2, robot=plant)
    assert err is not None  # ASSC has an estimate psi_hat
    after = t >= sc.convergence_time
    en_a, en_b = np.linalg.norm(a.result.e, axis=1), np.linalg.norm(b.result.e, axis=1)
    load_seeds = tuple(
        (_nan_if_none(r["load_peak_before"]), _nan_if_none(r["load_peak_after"])) for r in per_seed["assc"]
    )
    load_mean = np.mean(np.asarray(load_seeds, dtype=float), axis=0)
    extra: dict[str, Any] = {}
    checks: dict[str, Any] = {}
    steps: dict[str, Any] = {}
    paths: dict[str, Any] = {}
    gain_study: dict[str, Any] = {}
    if extras:
        paths = {"ASSC": wrist_paths(a.result, plant), "ASC": wrist_paths(b.result, plant)}
        quiet = simulate(ctrl["assc"], dataclasses.replace(sc, disturbance="none"), robot=plant)
        extra["weights_settle_no_disturbance"], extra["weights_deviation_no_disturbance"] = _weight_settle(
            quiet, sc, rules.weights_band
        )
        half = simulate(ctrl["asc"], dataclasses.replace(sc, step=sc.step / 2), robot=plant)
        quarter = simulate(ctrl["asc"], dataclasses.replace(sc, step=sc.step / 4), robot=plant)
        extra["asc_max_after_by_step"] = {
            f"{sc.step:g}": b.metrics.max_error_after_convergence,
            f"{sc.step / 2:g}": half.metrics.max_error_after_convergence,
            f"{sc.step / 4:g}": quarter.metrics.max_error_after_convergence,
        }
        one_second = dataclasses.replace(sc, duration=1.0)
        checks = {
            "ctc": compare_engines("ctc", dataclasses.replace(one_second, disturbance="none"), robot=plant),
            "assc": compare_engines(ctrl["assc"], one_second, robot=plant),
            "asc": compare_engines(ctrl["asc"], one_second, robot=plant),
        }
        steps = {name: step_study(ctrl[name], sc, robot=plant) for name in ("assc", "asc")}
        gain_study["rho"] = rho  # the same laws with the gains brought to the lightest mode's step limit
        gain_study["runs"] = {
            f"{name.upper()} (x{rho:.3g})": simulate(scaled(ctrl[name], rho), sc, robot=plant)
            for name in ("assc", "asc")
        }
    ev = SimulationEvidence(
        weights_settle=weights_settle,
        weights_deviation=weights_dev,
        weights_band=rules.weights_band,
        approx_min=float(err[after].min()) if after.any() else float("inf"),
        approx_median=float(np.median(err[after])) if after.any() else float("inf"),
        assc=stats["assc"],
        asc=stats["asc"],
        n_seeds=len(seeds),
        assc_better_after_fraction=better_after,
        settle=Pair(
            settling_time(t, en_a, rules.settle_threshold),
            settling_time(t, en_b, rules.settle_threshold),
        ),
        settle_threshold=rules.settle_threshold,
        load=LoadPeaks(float(load_mean[0]), float(load_mean[1]), load_seeds),
        convergence_time=sc.convergence_time,
        cutoff=sc.chattering_cutoff,
        **extra,
    )
    return SimulationStudy(ev, runs, per_seed, err, checks, steps, paths, HEADLINE, gain_study)


def evidence(
    inputs: Inputs | None = None,
    robot: Any = None,
    *,
    seed: int = 0,
    seeds: Sequence[int] = range(4),
    workers: int | None = 1,
) -> SimulationEvidence:
    """The simulation claims' evidence at these assumed values (:func:`measure` without the report's extras)."""
    return measure(inputs, robot, seed=seed, seeds=seeds, workers=workers).evidence


# ----------------------------------------------------------------------------- the claims and their rules
def _weights_converge(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """Within ``weights_band`` of their mean over the 10 s before the load change, and staying there, from
    some time before the scenario's convergence time."""
    ws, tc = ev.weights_settle, ev.convergence_time
    return Judgement(CONFIRMED if ws <= tc else REFUTED, float(tc - ws) if np.isfinite(ws) else -float(tc))


def _approx(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """||psi - psi_hat|| reaches 1e-5 N m after the convergence time (margin in decades)."""
    am = ev.approx_min
    margin = np.inf if am <= 0 else (-np.inf if not np.isfinite(am) else float(np.log10(1e-5 / am)))
    return Judgement(CONFIRMED if am <= 1e-5 else REFUTED, margin)


def _n_seeds(ev: SimulationEvidence) -> int:
    return min(len(ev.assc.per_seed), len(ev.asc.per_seed))


def _tracks_better(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """ASSC better on both the seeds' mean RMS error and their mean max error after convergence (margin: the
    smaller of the two log ratios); not checkable where the margin's interval over the seeds contains zero."""
    a, b = ev.assc, ev.asc
    better = a.rms < b.rms and a.max_after < b.max_after

    def margins_of(idx: Any) -> Any:
        (ra, ma, _, _), (rb, mb, _, _) = a.means(idx), b.means(idx)
        return np.minimum(np.log(rb / ra), np.log(mb / ma))

    margin = float(min(np.log(b.rms / a.rms), np.log(b.max_after / a.max_after)))
    return significant(CONFIRMED if better else REFUTED, margin, seed_interval(margins_of, _n_seeds(ev)))


def _converges_faster(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """ASSC's error stays below the threshold earlier than ASC's (margin in seconds)."""
    sa, sb = ev.settle.assc, ev.settle.asc
    margin = float(sb - sa) if np.isfinite(sa) and np.isfinite(sb) else (np.inf if np.isfinite(sa) else -np.inf)
    return Judgement(CONFIRMED if sa < sb else REFUTED, margin)


def _load_change(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """ASSC's peak error after the load change at most ``load_ratio`` times the peak before it (the seeds' means;
    margin: the log of their ratio to the rule's); not checkable where its interval over the seeds contains zero."""
    ld = ev.load
    ok = ld.after <= rules.load_ratio * ld.before
    margin = float(np.log(rules.load_ratio * ld.before / ld.after))
    if not np.isfinite(margin):
        return Judgement(CONFIRMED if ok else REFUTED, margin)

    def margins_of(idx: Any) -> Any:
        before, after = ld.means(idx)
        return np.log(rules.load_ratio * before / after)

    return significant(CONFIRMED if ok else REFUTED, margin, seed_interval(margins_of, len(ld.per_seed)))


def chattering_ratios(ev: SimulationEvidence) -> tuple[float, float]:
    """ASSC / ASC of the torque's total variation and of its energy above the cutoff (inf where only ASC's is
    zero, NaN where both are: no chattering to compare, which the rule does not count as eliminated)."""

    def ratio(a: float, b: float) -> float:
        return a / b if b > 0 else (float("inf") if a > 0 else float("nan"))

    return ratio(ev.assc.tv, ev.asc.tv), ratio(ev.assc.hf, ev.asc.hf)


def _chattering(ev: SimulationEvidence, rules: ClaimRules) -> Judgement:
    """'Significantly eliminated': both ratios at most ``chattering_ratio``; not checkable where the margin's
    interval over the seeds contains zero."""
    tv_ratio, hf_ratio = chattering_ratios(ev)
    ok = tv_ratio <= rules.chattering_ratio and hf_ratio <= rules.chattering_ratio
    margin = rules.chattering_ratio - max(tv_ratio, hf_ratio)
    finite = np.isfinite(margin) and not (np.isnan(tv_ratio) or np.isnan(hf_ratio))
    if not finite:
        return Judgement(CONFIRMED if ok else REFUTED)

    def margins_of(idx: Any) -> Any:
        (_, _, ta, ha), (_, _, tb, hb) = ev.assc.means(idx), ev.asc.means(idx)
        return rules.chattering_ratio - np.maximum(ta / tb, ha / hb)

    return significant(CONFIRMED if ok else REFUTED, float(margin), seed_interval(margins_of, _n_seeds(ev)))


_PLANT = ("model.g",)  # the plant is eq. (18) with the inputs' gravity (and, with printing precision, kappas)
_GAINS = ("assc.K", "assc.K2")  # ASSC's stated gains that the flip-point search may move
_ASSC = (*_PLANT, "assc.F", *_GAINS, "scenario.disturbance_interval")
_BOTH = (*_PLANT, "assc.F", "asc.F", "asc.beta0", *_GAINS, "scenario.disturbance_interval")

CLAIMS = (
    ClaimSpec(
        "sim.weights_converge",
        "the weights converge quickly",
        "Sec. 3.1, Fig. 6",
        (*_ASSC, "scenario.convergence_time", "rules.weights_band"),
        _weights_converge,
        "fig6",
    ),
    ClaimSpec(
        "sim.approx_1e-5",
        "the approximation error reaches 10^-5",
        "Sec. 3.1, Fig. 7",
        (*_ASSC, "scenario.convergence_time"),
        _approx,
        "fig7",
    ),
    ClaimSpec(
        "sim.assc_tracks_better",
        "the tracking performance of ASSC is better than ASC",
        "Sec. 3.1, Figs. 8-11",
        (*_BOTH, "scenario.convergence_time"),
        _tracks_better,
        "fig8",
    ),
    ClaimSpec(
        "sim.assc_converges_faster",
        "ASSC converges to the overall system error faster than ASC",
        "Sec. 3.1",
        (*_BOTH, "rules.settle_threshold"),
        _converges_faster,
        "fig9",
    ),
    ClaimSpec(
        "sim.load_change",
        "the control torque changes large enough ... to ensure ASSC tracking error performance",
        "Sec. 3.1, Figs. 6 and 12",
        (*_ASSC, "rules.load_ratio"),
        _load_change,
        "fig12",
    ),
    ClaimSpec(
        "sim.chattering",
        "ASSC has significantly eliminated the chattering phenomenon",
        "Sec. 3.1, Figs. 12-13",
        (*_BOTH, "scenario.convergence_time", "scenario.chattering_cutoff", "rules.chattering_ratio"),
        _chattering,
        "fig13",
    ),
)

PART = Part(
    "sim",
    "closed-loop simulation of ASSC and ASC on the paper's scenario (Sec. 3.1)",
    CLAIMS,
    evidence,
    (("seeds", (0, 1, 2, 3)),),
    kappas=True,
    cost="12 fast-engine runs of 50 s, about 8 s",
)
