"""The evidence sentences of the simulation claims (:mod:`assc_verify.claims.simulation`)."""

from __future__ import annotations

import numpy as np

from assc_verify.claims.rules import ClaimRules
from assc_verify.claims.simulation import SimulationEvidence, chattering_ratios

MARGIN_UNITS = {"sim.assc_tracks_better": " (log of the ratio)", "sim.load_change": " (log of the ratio)"}
"""What the margin of a claim is measured in, where the sentence gives it with its interval over the seeds."""


def _when(t: float) -> str:
    return "never" if not np.isfinite(t) else f"{t:.3g} s"


def weights_converge(ev: SimulationEvidence, rules: ClaimRules) -> str:
    tc = ev.convergence_time
    text = (
        f"Rule: ||W_hat(t) - mean W_hat||_F within {ev.weights_band:.0%} of ||mean W_hat||_F (mean over the 10 s "
        f"before the load change) from some t <= {tc:g} s on. Settling: {_when(ev.weights_settle)}; after "
        f"{tc:g} s the weights still wander by up to {ev.weights_deviation:.0%} of that norm."
    )
    if ev.weights_settle_no_disturbance is not None and ev.weights_deviation_no_disturbance is not None:
        text += (
            f" Without the disturbance: settling {_when(ev.weights_settle_no_disturbance)}, "
            f"wander up to {ev.weights_deviation_no_disturbance:.0%}: the network keeps adapting along "
            "the periodic reference."
        )
    return text


def approx(ev: SimulationEvidence, rules: ClaimRules) -> str:
    am = ev.approx_min
    if am > 1e-5:
        return (
            f"||psi - psi_hat|| (psi of eq. 4 from the true model at each logged state) never goes below "
            f"{am:.3g} N m after t = {ev.convergence_time:g} s; its median there is {ev.approx_median:.3g} N m."
        )
    return f"||psi - psi_hat|| reaches {am:.3g} N m."


def tracks_better(ev: SimulationEvidence, rules: ClaimRules) -> str:
    a, b = ev.assc, ev.asc
    text = (
        f"Mean over {ev.n_seeds} disturbance seeds: RMS ||e|| over the run ASSC {a.rms:.4g} vs ASC "
        f"{b.rms:.4g} rad; max ||e|| after {ev.convergence_time:g} s ASSC {a.max_after:.3g} vs ASC "
        f"{b.max_after:.3g} rad; ASSC better after convergence in {ev.assc_better_after_fraction:.0%} "
        "of the seeds (rule: better on both numbers)."
    )
    if ev.asc_max_after_by_step is not None:
        text += (
            " ASSC wins on RMS through the faster initial transient. "
            "ASC's post-convergence error is the discrete-time chattering of its sgn term and shrinks with "
            "the step (max ||e|| after convergence, seed 0, by RK4 step: "
            + ", ".join(f"{k} s: {v:.2g} rad" for k, v in ev.asc_max_after_by_step.items())
            + "), so a finer integration only widens ASC's lead."
        )
    return text


def converges_faster(ev: SimulationEvidence, rules: ClaimRules) -> str:
    return (
        f"time after which ||e|| stays below {ev.settle_threshold:g} rad (seed 0): ASSC {ev.settle.assc:.3g} s, "
        f"ASC {ev.settle.asc:.3g} s."
    )


def load_change(ev: SimulationEvidence, rules: ClaimRules) -> str:
    return (
        f"Mean over {len(ev.load.per_seed) or ev.n_seeds} seeds, ASSC max ||e|| in the 10 s before the load change "
        f"{ev.load.before:.3g} rad, in the 20 s after it {ev.load.after:.3g} rad (rule: at most "
        f"{rules.load_ratio:g} times the level before)."
    )


def chattering(ev: SimulationEvidence, rules: ClaimRules) -> str:
    a, b = ev.assc, ev.asc
    tv_ratio, hf_ratio = chattering_ratios(ev)
    return (
        f"Mean over {ev.n_seeds} seeds, ASSC / ASC: total variation of tau {a.tv:.4g} / {b.tv:.4g} "
        f"N m/s (ratio {tv_ratio:.2f}); torque energy above {ev.cutoff:g} Hz {a.hf:.3g} / {b.hf:.3g} "
        f"(ratio {hf_ratio:.2f}). Rule: 'significantly eliminated' needs both ratios <= "
        f"{rules.chattering_ratio:g}. Both controllers' torques after convergence are dominated by the "
        "+/-0.5 N m random disturbance they cancel."
    )


SENTENCES = {
    "sim.weights_converge": weights_converge,
    "sim.approx_1e-5": approx,
    "sim.assc_tracks_better": tracks_better,
    "sim.assc_converges_faster": converges_faster,
    "sim.load_change": load_change,
    "sim.chattering": chattering,
}
