"""The experiment claims of Sec. 3.2 (Figs. 14-16), judged on the emulated rig.

:func:`evidence` runs the emulated experiment (ASSC and ASC warm-started, ASSC from zero weights) and the two
stability computations at the paper's period, and measures what the four claims' rules read (an
:class:`ExperimentEvidence`); :func:`measure` also keeps the runs and, with ``extras``, what only the report
shows.  Each claim is declared below with its rule.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from assc_verify.claims.assumptions import Inputs
from assc_verify.claims.core import (
    CONFIRMED,
    NOT_CHECKABLE,
    REFUTED,
    ClaimSpec,
    Judgement,
    Part,
    seed_interval,
    significant,
)
from assc_verify.claims.rules import ClaimRules
from assc_verify.experiment.hardware import PAPER_BOUNDS, Hardware
from assc_verify.spread import seed_means

HARDWARE = tuple(
    f"hardware.{f.name}"
    for f in dataclasses.fields(Hardware)
    if f.metadata.get("provenance") == "assumed" and f.metadata["plausible"].swept
)
"""The swept assumptions of the emulated rig (motor, gearbox, bridge, encoder)."""


@dataclass(frozen=True)
class RunStats:
    """Emulated runs of one controller: RMS of ||e|| over the run, its max after the convergence time (inf if it
    diverged) and its RMS before [rad]; means over the warm-start seeds, and each seed's (rms, max_after,
    rms_before) in the seeds' order (one entry for a run no seed changes: the zero-weights start)."""

    rms: float
    max_after: float
    rms_before: float
    per_seed: tuple[tuple[float, float, float], ...] = ()

    def means(self, idx: Any) -> tuple[Any, Any, Any]:
        """(rms, max_after, rms_before) averaged over the seeds ``idx`` (indices into the seeds, one row per
        resample); a single entry stands for every seed."""
        m = seed_means(self.per_seed, idx)
        return m[..., 0], m[..., 1], m[..., 2]


@dataclass(frozen=True)
class ExperimentEvidence:
    """What the experiment claims' rules read.

    Attributes:
        period: the control period [s].
        bounds: the paper's error bounds per joint [rad].
        max_after, asc_max_after: ASSC's and ASC's max abs(e_i) after the convergence time per joint, means over
            the warm-start seeds [rad] (None if a run does not reach it).
        saturated: share of the control instants with a clipped duty, per joint (the run of the report's seed).
        diverged: whether an ASSC run diverged.
        assc, asc, zero: ASSC and ASC warm-started, ASSC from zero weights.
        max_after_per_seed: ASSC's max abs(e_i) after the convergence time per joint, per warm-start seed [rad].
        n_seeds: how many warm-start seeds (the seeds of the simulations whose final weights start the runs).
        convergence_time: the experiment's convergence time [s].
        radius: spectral radius of one period's linearisation of ASSC's loop at ``period``.
        sim_stable, sim_last_error: whether the unsaturated, unquantised loop settles, and its last error [rad].
        largest_stable_period, largest_stable_period_ideal: with the motors, with an ideal torque source [s].
        reflected_inertia: N^2 J_m [kg m^2]; back_emf_damping: N^2 k_t k_e / R [N m s/rad];
        stall_torque: at the joint [N m]; resolution: joint angle per encoder count [rad].
    """

    period: float
    bounds: tuple[float, ...]
    max_after: tuple[float, ...] | None
    asc_max_after: tuple[float, ...] | None
    saturated: tuple[float, ...]
    diverged: bool
    assc: RunStats
    asc: RunStats
    zero: RunStats
    convergence_time: float
    radius: float
    sim_stable: bool
    sim_last_error: float
    largest_stable_period: float
    largest_stable_period_ideal: float
    reflected_inertia: float
    back_emf_damping: float
    stall_torque: float
    resolution: float
    max_after_per_seed: tuple[tuple[float, ...], ...] = ()
    n_seeds: int = 1

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class ExperimentStudy:
    """What :func:`measure` measured: the claims' Evidence, the runs for the figures, and the report's extras."""

    evidence: ExperimentEvidence
    runs: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)


def measure(
    inputs: Inputs | None = None,
    robot: Any = None,
    *,
    seed: int = 0,
    seeds: Sequence[int] = range(4),
    extras: bool = False,
    claims: Sequence[str] | None = None,
    duration: float | None = None,
) -> ExperimentStudy:
    """Emulate the experiment and measure what the claims' rules read.

    The rig has no noise of its own (no disturbance is injected, the encoder is homed); what varies from run to
    run is the warm start, the final weights of a seeded simulation.  The comparisons are means over ``seeds``
    of it, with their spread.

    Args:
        inputs: the assumed values (default every default).
        robot: the robot on the rig (the rig's motor, gearbox, H-bridge and encoder on each of its joints, the
            paper's digital loop); None: the robot the inputs describe (the paper's, at its printed table).
        seed: the seed of the simulation whose final weights start the runs of the figures (and the stability
            computations).
        seeds: the warm-start seeds whose runs the comparisons average.
        extras: also compute what only the report's text and figures use: the effects switched off in
            turn, the largest stable period's attribution to the effects, the largest stable period against K
            and against the rotor inertia, the (period, K) map.
        claims: measure only what these claims' rules read (:data:`NEEDS`); the rest of the Evidence is NaN or
            empty, for no rule but theirs to read (``Part.judge(..., only=...)``).  Default every claim.
        duration: the emulated time of each run [s] (None: the setup's, 50 s), the errors after convergence
            from the setup's convergence time or half the run, whichever is earlier.
    """
    from assc_verify._check import seed_list
    from assc_verify.control import make_controller
    from assc_verify.errors import OptionError
    from assc_verify.experiment.analysis import largest_stable_period, spectral_radius, stable_by_simulation, with_gain
    from assc_verify.experiment.emulate import norm_stats, run_experiment
    from assc_verify.experiment.hardware import Effects

    if robot is not None and any(k.startswith("model.") for k in (inputs.values if inputs else {})):
        raise OptionError("robot", robot.name, "has its own model: the inputs' kappas are the paper's robot's")
    seeds = seed_list(seeds, "warm-start")
    if claims is not None:
        unknown = [c for c in claims if c not in NEEDS]
        if unknown:
            raise OptionError("claims", unknown[0], f"not an experiment claim; they are {', '.join(NEEDS)}")
        if extras:
            raise OptionError("claims", tuple(claims), "the report's extras need every run: leave claims out")
    need = set().union(*(NEEDS[c] for c in (NEEDS if claims is None else claims)))
    inputs = inputs or Inputs()
    # the paper's robot at its printed table (the experiment's claims do not read model.*), or the robot given
    rig = Inputs().robot() if robot is None else robot
    hw = inputs.hardware()
    setup = inputs.experiment(seed=seed)
    if duration is not None:
        setup = dataclasses.replace(
            setup, duration=float(duration), convergence_time=min(setup.convergence_time, duration / 2)
        )
    loop = inputs.loop()
    # the paper's gains, ASSC's K as the inputs state it (a value the flip-point search may move)
    assc = with_gain(make_controller("assc"), inputs.gains("assc").K)
    asc = make_controller("asc")
    laws = {"assc": assc, "asc": asc}
    by_seed = {
        k: {
            name: run_experiment(law, setup=dataclasses.replace(setup, seed=k), hardware=hw, loop=loop, robot=rig)
            for name, law in laws.items()
            if name in need
        }
        for k in dict.fromkeys((seed, *seeds))
    }
    runs = dict(by_seed[seed])
    if "zero" in need:
        runs["assc_zero"] = run_experiment(
            assc, setup=dataclasses.replace(setup, warm_start="zero"), hardware=hw, loop=loop, robot=rig
        )
    nan = float("nan")
    stable = "stability" in need
    radius = spectral_radius(assc, hardware=hw, loop=loop, robot=rig) if stable else nan
    sim_stable, sim_last = stable_by_simulation(assc, hardware=hw, loop=loop, robot=rig) if stable else (False, nan)
    ct = setup.convergence_time

    def stats(name: str) -> RunStats:
        if name not in runs:  # not measured: no rule that is judged reads it
            return RunStats(nan, nan, nan, ())
        rows = [
            norm_stats(r.run, ct) for r in ([runs[name]] if name == "assc_zero" else [by_seed[k][name] for k in seeds])
        ]
        per_seed = tuple((x["rms"], x["max_after"], x["rms_before"]) for x in rows)
        m = np.mean(np.asarray(per_seed, dtype=float), axis=0)
        return RunStats(float(m[0]), float(m[1]), float(m[2]), per_seed)

    def joint_means(name: str) -> tuple[tuple[float, ...] | None, tuple[tuple[float, ...], ...]]:
        if name not in runs:
            return None, ()
        rows = [by_seed[k][name].max_error_after_convergence for k in seeds]
        reached = [r for r in rows if r is not None]
        if len(reached) < len(rows):
            return None, ()
        per_seed = tuple(tuple(float(v) for v in r) for r in reached)
        return tuple(float(v) for v in np.mean(np.asarray(per_seed), axis=0)), per_seed

    max_after, max_after_per_seed = joint_means("assc")
    ev = ExperimentEvidence(
        period=loop.period,
        bounds=tuple(PAPER_BOUNDS),
        max_after=max_after,
        asc_max_after=joint_means("asc")[0],
        saturated=tuple(runs["assc"].saturated_fraction) if "assc" in runs else (),
        diverged=any(bool(by_seed[k]["assc"].run.diverged) for k in seeds) if "assc" in runs else False,
        assc=stats("assc"),
        asc=stats("asc"),
        zero=stats("assc_zero"),
        convergence_time=ct,
        radius=radius,
        sim_stable=bool(sim_stable),
        sim_last_error=sim_last,
        largest_stable_period=largest_stable_period(assc, hardware=hw, loop=loop, robot=rig) if stable else nan,
        largest_stable_period_ideal=(
            largest_stable_period(assc, hardware=hw, loop=loop, effects=Effects(ideal=True), robot=rig)
            if stable
            else nan
        ),
        reflected_inertia=hw.reflected_inertia,
        back_emf_damping=hw.back_emf_damping,
        stall_torque=hw.stall_torque,
        resolution=hw.joint_resolution,
        max_after_per_seed=max_after_per_seed,
        n_seeds=len(seeds),
    )
    study = ExperimentStudy(ev, runs)
    if extras:
        from assc_verify.experiment.analysis import effect_table, period_attribution, stability_map
        from assc_verify.kinematics.fk import CasadiKinematics

        plant = rig  # the wrist point and its reference along ASSC's and ASC's runs [m], for the figure
        kin = CasadiKinematics(plant.rigid_body, plant.tool_frame)
        q_of = plant.angle_map.q_from_phi
        study.extras["tool_paths"] = {
            label: (kin.position(q_of(runs[k].run.phi)), kin.position(q_of(runs[k].run.phid)))
            for label, k in (("ASSC", "assc"), ("ASC", "asc"))
        }

        study.extras["effects"] = effect_table(assc, hardware=hw, loop=loop, setup=setup, robot=rig)
        study.extras["period_attribution"] = period_attribution(assc, hardware=hw, loop=loop, robot=rig)
        gains = [2.0, 3.0, 5.0, 8.0, 12.0, 18.0, 25.0]
        study.extras["period_vs_K"] = [
            [K, largest_stable_period(with_gain(assc, K), hardware=hw, loop=loop, points=4, robot=rig)] for K in gains
        ]
        inertias = [0.0, 5e-7, 1e-6, 2.5e-6, 5e-6, 1e-5, 2e-5]
        study.extras["period_vs_Jm"] = [
            [
                J,
                largest_stable_period(
                    assc,
                    hardware=dataclasses.replace(hw, rotor_inertia=J) if J > 0 else hw,
                    loop=loop,
                    effects=None if J > 0 else Effects(rotor_inertia=False),
                    points=4,
                    robot=rig,
                ),
            ]
            for J in inertias
        ]
        study.extras["map"] = stability_map(
            assc, [1e-3, 2e-3, 3e-3, 5e-3, 7e-3, 1e-2, 1.5e-2], [2.0, 3.0, 5.0, 8.0, 12.0, 25.0], hardware=hw, robot=rig
        )
    return study


def evidence(
    inputs: Inputs | None = None,
    robot: Any = None,
    *,
    seed: int = 0,
    seeds: Sequence[int] = range(4),
    claims: Sequence[str] | None = None,
) -> ExperimentEvidence:
    """The experiment claims' evidence at these assumed values (:func:`measure` without the extras; ``claims``:
    only what those claims read)."""
    return measure(inputs, robot, seed=seed, seeds=seeds, claims=claims).evidence


# ----------------------------------------------------------------------------- the claims and their rules
def bounds_hold(max_after: Sequence[float] | None, bounds: Any = PAPER_BOUNDS) -> bool | None:
    """The rule of ``exp.error_bounds``: every joint's max error after convergence within its bound; None on an
    arm whose joints are not the bounds' (the paper's are its three joints')."""
    if max_after is None:
        return False
    if len(max_after) != len(bounds):
        return None
    return bool(np.all(np.asarray(max_after) <= np.asarray(bounds)))


def tracks_better(a: RunStats, b: RunStats) -> bool:
    """The rule of ``exp.assc_tracks_better``: smaller RMS ||e|| and smaller max ||e|| after convergence."""
    return a.rms < b.rms and a.max_after < b.max_after


def _error_bounds(ev: ExperimentEvidence, rules: ClaimRules) -> Judgement:
    """Every joint within the paper's bound after convergence, on the seeds' means (margin: log of the smallest
    bound / error); not checkable where its interval over the seeds contains zero, or on an arm whose joints are
    not the paper's three (the bounds are per joint)."""
    if ev.max_after is None:
        return Judgement(REFUTED if ev.diverged else NOT_CHECKABLE)
    if len(ev.max_after) != len(ev.bounds):  # the paper's bounds are its three joints': no bound for another arm's
        return Judgement(NOT_CHECKABLE)
    bounds = np.asarray(ev.bounds)
    ratio = bounds / np.maximum(np.asarray(ev.max_after), 1e-300)
    verdict = CONFIRMED if bounds_hold(ev.max_after, bounds) else REFUTED
    margin = float(np.log(ratio.min()))

    def margins_of(idx: Any) -> Any:
        m = seed_means(ev.max_after_per_seed, idx)
        return np.log((bounds / np.maximum(m, 1e-300)).min(axis=-1))

    return significant(verdict, margin, seed_interval(margins_of, len(ev.max_after_per_seed)))


def _tracks_better(ev: ExperimentEvidence, rules: ClaimRules) -> Judgement:
    """Smaller mean RMS and mean max error after convergence over the seeds (margin: the smaller log ratio); not
    checkable where its interval over the seeds contains zero."""
    a, b = ev.assc, ev.asc
    if not (np.isfinite(a.max_after) and np.isfinite(b.max_after)):
        return Judgement(CONFIRMED if tracks_better(a, b) else REFUTED)
    margin = float(min(np.log(b.rms / a.rms), np.log(b.max_after / a.max_after)))

    def margins_of(idx: Any) -> Any:
        (ra, ma, _), (rb, mb, _) = a.means(idx), b.means(idx)
        return np.minimum(np.log(rb / ra), np.log(mb / ma))

    n = min(len(a.per_seed), len(b.per_seed))
    return significant(CONFIRMED if tracks_better(a, b) else REFUTED, margin, seed_interval(margins_of, n))


def _warm_start(ev: ExperimentEvidence, rules: ClaimRules) -> Judgement:
    """The warm start has the smaller RMS error before the convergence time (the seeds' mean against the zero
    weights' run, which no seed changes); not checkable where the margin's interval over the seeds contains zero."""
    a, z = ev.assc, ev.zero
    margin = float(np.log(z.rms_before / a.rms_before))

    def margins_of(idx: Any) -> Any:
        return np.log(z.means(idx)[2] / a.means(idx)[2])

    verdict = CONFIRMED if a.rms_before < z.rms_before else REFUTED
    return significant(verdict, margin, seed_interval(margins_of, len(a.per_seed)))


def _period_stable(ev: ExperimentEvidence, rules: ClaimRules) -> Judgement:
    """Stable at the paper's period by both the linearisation and the unclipped run; refuted when both say
    unstable; not checkable when they disagree (margin: log of the largest stable period / the period)."""
    lin, sim = ev.radius < 1.0, ev.sim_stable
    verdict = CONFIRMED if lin and sim else (REFUTED if not lin and not sim else NOT_CHECKABLE)
    return Judgement(verdict, float(np.log(ev.largest_stable_period / ev.period)))


NEEDS = {
    "exp.error_bounds": {"assc"},
    "exp.assc_tracks_better": {"assc", "asc"},
    "exp.warm_start": {"assc", "zero"},
    "exp.period_stable": {"stability"},
}
"""What each claim's rule reads: ASSC's and ASC's warm-started runs, ASSC's run from zero weights, the loop's
stability computations."""

STATED = ("hardware.gear_ratio", "loop.period", "assc.K")
"""The stated values the experiment's evidence reads (the flip-point search's what it would take)."""
_READS = (*HARDWARE, *STATED, "experiment.convergence_time")

CLAIMS = (
    ClaimSpec(
        "exp.error_bounds",
        "ASSC's tracking error does not exceed 5.10^-3 rad for the first joint, 5.10^-3 rad for the second "
        "joint, and 0.02 rad for the third joint",
        "Sec. 3.2, Fig. 14",
        _READS,
        _error_bounds,
        "fig14",
    ),
    ClaimSpec(
        "exp.assc_tracks_better",
        "indicating that ASSC has a smaller tracking error than ASC",
        "Sec. 3.2, Figs. 14-15",
        _READS,
        _tracks_better,
        "fig15",
    ),
    ClaimSpec(
        "exp.warm_start",
        "To make the network training process fast, we use the convergence weights in the simulation",
        "Sec. 3.2",
        _READS,
        _warm_start,
        "warm",
    ),
    ClaimSpec(
        "exp.period_stable",
        "We use the STM32F407 microcontroller to implement the controllers ... with sampling time 0.01s",
        "Sec. 3.2 with Sec. 3.1",
        (*HARDWARE, *STATED),
        _period_stable,
        "map",
    ),
)

PART = Part(
    "exp",
    "the experiment of Sec. 3.2 on the emulated rig",
    CLAIMS,
    evidence,
    (("seeds", (0, 1, 2, 3)),),
    cost="nine emulated 50 s experiments (four warm-start seeds) and two stability computations, about 12 s",
)
