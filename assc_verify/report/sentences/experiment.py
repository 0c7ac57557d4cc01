"""The evidence sentences of the experiment claims (:mod:`assc_verify.claims.experiment`)."""

from __future__ import annotations

from collections.abc import Sequence

from assc_verify.claims.experiment import ExperimentEvidence
from assc_verify.claims.rules import ClaimRules


def _fmt(x: Sequence[float] | None) -> str:
    return (
        "none (the run is shorter than the convergence time)"
        if x is None
        else ("(" + ", ".join(f"{v:.2g}" for v in x) + ") rad")
    )


MARGIN_UNITS = {
    "exp.error_bounds": " (log of the smallest bound / error)",
    "exp.assc_tracks_better": " (log of the ratio)",
    "exp.warm_start": " (log of the ratio)",
}
"""What the margin of a claim is measured in, where the sentence gives it with its interval over the seeds."""


def _seeds(ev: ExperimentEvidence) -> str:
    return f"mean over {ev.n_seeds} warm-start seeds" if ev.n_seeds > 1 else "one warm-start seed"


def error_bounds(ev: ExperimentEvidence, rules: ClaimRules) -> str:
    sat = ", ".join(f"{s:.0%}" for s in ev.saturated)
    joints = len(ev.saturated) or len(ev.bounds)
    other = ev.max_after is not None and len(ev.max_after) != len(ev.bounds)
    return (
        f"Emulated experiment at T = {ev.period:g} s (motors, bridge, encoder, warm start): ASSC's max "
        f"abs(e_i) after {ev.convergence_time:g} s, {_seeds(ev)}, {_fmt(ev.max_after)} against the paper's "
        f"({', '.join(f'{b:g}' for b in ev.bounds)}) rad; duty clipped at {sat} of the control instants "
        f"(joints 1-{joints})."
        + (
            f" The paper's bounds are for its arm's three joints; this arm has {len(ev.max_after or ())}, so no "
            "bound applies to its joints."
            if other
            else ""
        )
    )


def tracks_better(ev: ExperimentEvidence, rules: ClaimRules) -> str:
    a, b = ev.assc, ev.asc
    return (
        f"Emulated experiment ({_seeds(ev)}): RMS ||e|| over the run ASSC {a.rms:.3g} vs ASC {b.rms:.3g} rad; max "
        f"||e|| after {ev.convergence_time:g} s ASSC {a.max_after:.3g} vs ASC {b.max_after:.3g} rad "
        "(rule: smaller on both)."
    )


def warm_start(ev: ExperimentEvidence, rules: ClaimRules) -> str:
    a, z = ev.assc, ev.zero
    return (
        f"ASSC's RMS ||e|| over the first {ev.convergence_time:g} s: warm start (final weights of the "
        f"seeded simulation, {_seeds(ev)}) {a.rms_before:.4g} rad, zero weights {z.rms_before:.4g} rad; after "
        f"convergence max ||e|| {a.max_after:.3g} vs {z.max_after:.3g} rad (rule: the warm start has "
        "the smaller early error)."
    )


def period_stable(ev: ExperimentEvidence, rules: ClaimRules) -> str:
    lin, sim = ev.radius < 1.0, ev.sim_stable
    return (
        f"With the motors in the loop (reflected rotor inertia N^2 J_m = {ev.reflected_inertia:.3g} kg m^2, "
        f"back-EMF damping N^2 k_t k_e / R = {ev.back_emf_damping:.3g} N m s/rad) the paper's ASSC gains at "
        f"T = {ev.period:g} s: spectral radius of one period's linearisation {ev.radius:.3g} "
        f"({'stable' if lin else 'unstable'}); the unsaturated, unquantised loop "
        f"{'settles' if sim else 'diverges'}. Largest stable period {ev.largest_stable_period * 1e3:.3g} ms with "
        f"the motors, {ev.largest_stable_period_ideal * 1e3:.3g} ms with an ideal torque source. "
        + ("With the duty clipped, the instability shows as a limit cycle instead of a divergence." if not lin else "")
    )


SENTENCES = {
    "exp.error_bounds": error_bounds,
    "exp.assc_tracks_better": tracks_better,
    "exp.warm_start": warm_start,
    "exp.period_stable": period_stable,
}
