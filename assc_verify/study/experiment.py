"""The experiment claims of Sec. 3.2 as functions of the assumed values, judged on the emulation.

:func:`experiment_evidence` runs the emulated experiment (ASSC and ASC warm-started, ASSC from zero)
and the two stability computations at the paper's period; :func:`experiment_claims` decides the
four rows from those numbers.

Assumptions read: every swept ``hardware.*`` value (motor, gearbox, bridge, encoder) and
``experiment.convergence_time``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from assc_verify.experiment.hardware import PAPER_BOUNDS, DigitalLoop, Hardware
from assc_verify.study.assumptions import Inputs
from assc_verify.study.claims import CONFIRMED, NOT_CHECKABLE, REFUTED, Claim

INPUTS = tuple(
    f"hardware.{f.name}"
    for f in dataclasses.fields(Hardware)
    if f.metadata.get("provenance") == "assumed" and f.metadata["plausible"].swept
) + ("experiment.convergence_time",)
"""The assumptions the experiment claims depend on."""

CLAIM_IDS = ("exp.error_bounds", "exp.assc_tracks_better", "exp.warm_start", "exp.period_stable")


@dataclass
class ExperimentStudy:
    """What :func:`experiment_evidence` measured: ``evidence`` for the rules, the runs for the figures."""

    evidence: dict[str, Any]
    runs: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)


def bounds_hold(max_after: list[float] | None, bounds: Any = PAPER_BOUNDS) -> bool:
    """The rule of ``exp.error_bounds``: every joint's max error after convergence within its bound."""
    return max_after is not None and bool(np.all(np.asarray(max_after) <= np.asarray(bounds)))


def tracks_better(a: dict[str, float], b: dict[str, float]) -> bool:
    """The rule of ``exp.assc_tracks_better``: smaller RMS ||e|| and smaller max ||e|| after convergence."""
    return a["rms"] < b["rms"] and a["max_after"] < b["max_after"]


def experiment_evidence(inputs: Inputs | None = None, *, seed: int = 0, extras: bool = False) -> ExperimentStudy:
    """Emulate the experiment and measure what the claims' rules read.

    Args:
        inputs: the assumed values (default every default).
        seed: the seed of the simulation whose final weights start the experiment.
        extras: also compute what only the report's text and figures use: the effects switched off in
            turn, the largest stable period against K and against the rotor inertia, the (period, K) map.
    """
    from assc_verify.control import make_controller
    from assc_verify.experiment.analysis import largest_stable_period, spectral_radius, stable_by_simulation
    from assc_verify.experiment.emulate import norm_stats, run_experiment
    from assc_verify.experiment.hardware import Effects

    inputs = inputs or Inputs()
    hw = inputs.hardware()
    setup = inputs.experiment(seed=seed)
    loop = DigitalLoop()
    assc, asc = make_controller("assc"), make_controller("asc")
    runs = {
        "assc": run_experiment(assc, setup=setup, hardware=hw, loop=loop),
        "asc": run_experiment(asc, setup=setup, hardware=hw, loop=loop),
        "assc_zero": run_experiment(assc, setup=dataclasses.replace(setup, warm_start="zero"), hardware=hw, loop=loop),
    }
    radius = spectral_radius(assc, hardware=hw, loop=loop)
    sim_stable, sim_last = stable_by_simulation(assc, hardware=hw, loop=loop)
    ev: dict[str, Any] = {
        "period": loop.period,
        "bounds": list(PAPER_BOUNDS),
        "max_after": runs["assc"].max_error_after_convergence,
        "asc_max_after": runs["asc"].max_error_after_convergence,
        "saturated": runs["assc"].saturated_fraction,
        "diverged": runs["assc"].run.diverged,
        "assc": norm_stats(runs["assc"].run, setup.convergence_time),
        "asc": norm_stats(runs["asc"].run, setup.convergence_time),
        "zero": norm_stats(runs["assc_zero"].run, setup.convergence_time),
        "convergence_time": setup.convergence_time,
        "radius": radius,
        "sim_stable": sim_stable,
        "sim_last_error": sim_last,
        "largest_stable_period": largest_stable_period(assc, hardware=hw, loop=loop),
        "largest_stable_period_ideal": largest_stable_period(assc, hardware=hw, loop=loop, effects=Effects(ideal=True)),
        "reflected_inertia": hw.reflected_inertia,
        "back_emf_damping": hw.back_emf_damping,
        "stall_torque": hw.stall_torque,
        "resolution": hw.joint_resolution,
    }
    study = ExperimentStudy(ev, runs)
    if extras:
        from assc_verify.experiment.analysis import effect_table, stability_map, with_gain

        study.extras["effects"] = effect_table(assc, hardware=hw, loop=loop, setup=setup)
        gains = [2.0, 3.0, 5.0, 8.0, 12.0, 18.0, 25.0]
        study.extras["period_vs_K"] = [
            [K, largest_stable_period(with_gain(assc, K), hardware=hw, loop=loop, points=4)] for K in gains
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
                ),
            ]
            for J in inertias
        ]
        study.extras["map"] = stability_map(
            assc, [1e-3, 2e-3, 3e-3, 5e-3, 7e-3, 1e-2, 1.5e-2], [2.0, 3.0, 5.0, 8.0, 12.0, 25.0], hardware=hw
        )
    return study


def _fmt(x: list[float] | None) -> str:
    return (
        "none (the run is shorter than the convergence time)"
        if x is None
        else ("(" + ", ".join(f"{v:.2g}" for v in x) + ") rad")
    )


def experiment_claims(ev: dict[str, Any], figures: dict[str, str] | None = None) -> list[Claim]:
    """The four experiment rows (Sec. 3.2, Figs. 14-16), decided from the measured numbers."""
    figures = figures or {}
    claims = []
    bounds = np.asarray(ev["bounds"])
    after = ev["max_after"]
    if after is None:
        verdict, margin = REFUTED if ev["diverged"] else NOT_CHECKABLE, None
    else:
        ratio = bounds / np.maximum(np.asarray(after), 1e-300)
        verdict = CONFIRMED if bounds_hold(after, bounds) else REFUTED
        margin = float(np.log(ratio.min()))
    sat = ", ".join(f"{s:.0%}" for s in ev["saturated"])
    claims.append(
        Claim(
            id="exp.error_bounds",
            quote="ASSC's tracking error does not exceed 5.10^-3 rad for the first joint, 5.10^-3 rad for the second "
            "joint, and 0.02 rad for the third joint",
            where="Sec. 3.2, Fig. 14",
            verdict=verdict,
            evidence=(
                f"Emulated experiment at T = {ev['period']:g} s (motors, bridge, encoder, warm start): ASSC's max "
                f"abs(e_i) after {ev['convergence_time']:g} s {_fmt(after)} against the paper's "
                f"({', '.join(f'{b:g}' for b in bounds)}) rad; duty clipped at {sat} of the control instants "
                "(joints 1-3)."
            ),
            figure=figures.get("fig14"),
            margin=margin,
        )
    )
    a, b = ev["assc"], ev["asc"]
    better = tracks_better(a, b)
    claims.append(
        Claim(
            id="exp.assc_tracks_better",
            quote="indicating that ASSC has a smaller tracking error than ASC",
            where="Sec. 3.2, Figs. 14-15",
            verdict=CONFIRMED if better else REFUTED,
            evidence=(
                f"Emulated experiment: RMS ||e|| over the run ASSC {a['rms']:.3g} vs ASC {b['rms']:.3g} rad; max "
                f"||e|| after {ev['convergence_time']:g} s ASSC {a['max_after']:.3g} vs ASC {b['max_after']:.3g} rad "
                "(rule: smaller on both)."
            ),
            figure=figures.get("fig15"),
            margin=float(min(np.log(b["rms"] / a["rms"]), np.log(b["max_after"] / a["max_after"])))
            if np.isfinite(a["max_after"]) and np.isfinite(b["max_after"])
            else None,
        )
    )
    z = ev["zero"]
    faster = a["rms_before"] < z["rms_before"]
    claims.append(
        Claim(
            id="exp.warm_start",
            quote="To make the network training process fast, we use the convergence weights in the simulation",
            where="Sec. 3.2",
            verdict=CONFIRMED if faster else REFUTED,
            evidence=(
                f"ASSC's RMS ||e|| over the first {ev['convergence_time']:g} s: warm start (final weights of the "
                f"seeded simulation) {a['rms_before']:.3g} rad, zero weights {z['rms_before']:.3g} rad; after "
                f"convergence max ||e|| {a['max_after']:.3g} vs {z['max_after']:.3g} rad (rule: the warm start has "
                "the smaller early error)."
            ),
            figure=figures.get("warm"),
            margin=float(np.log(z["rms_before"] / a["rms_before"])),
        )
    )
    lin = ev["radius"] < 1.0
    sim = bool(ev["sim_stable"])
    if lin and sim:
        verdict = CONFIRMED
    elif not lin and not sim:
        verdict = REFUTED
    else:
        verdict = NOT_CHECKABLE
    Ts = ev["largest_stable_period"]
    claims.append(
        Claim(
            id="exp.period_stable",
            quote="We use the STM32F407 microcontroller to implement the controllers ... with sampling time 0.01s",
            where="Sec. 3.2 with Sec. 3.1",
            verdict=verdict,
            evidence=(
                f"With the motors in the loop (reflected rotor inertia N^2 J_m = {ev['reflected_inertia']:.3g} kg m^2, "
                f"back-EMF damping N^2 k_t k_e / R = {ev['back_emf_damping']:.3g} N m s/rad) the paper's ASSC gains at "
                f"T = {ev['period']:g} s: spectral radius of one period's linearisation {ev['radius']:.3g} "
                f"({'stable' if lin else 'unstable'}); the unsaturated, unquantised loop "
                f"{'settles' if sim else 'diverges'}. Largest stable period {Ts * 1e3:.3g} ms with the motors, "
                f"{ev['largest_stable_period_ideal'] * 1e3:.3g} ms with an ideal torque source. "
                + (
                    "With the duty clipped, the instability shows as a limit cycle instead of a divergence."
                    if not lin
                    else ""
                )
            ),
            figure=figures.get("map"),
            margin=float(np.log(Ts / ev["period"])),
        )
    )
    return claims


def judge_experiment(inputs: Inputs | None = None, *, seed: int = 0) -> list[Claim]:
    """The four experiment claims judged at these assumed values (a pure function of its arguments)."""
    study = experiment_evidence(inputs, seed=seed)
    return experiment_claims(study.evidence)
