"""The evidence sentences of the claims on another robot (:mod:`assc_verify.claims.beyond`); their ids carry the
robot, so they are keyed ``beyond.*.<claim>``."""

from __future__ import annotations

from typing import Any

from assc_verify.claims.beyond import RobotSimulationEvidence
from assc_verify.claims.rules import ClaimRules


def fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3g}"


def bounded(ev: RobotSimulationEvidence, rules: ClaimRules) -> str:
    a = ev.assc_paper
    return (
        f"ASSC with the paper's gains {'stays bounded' if not a.diverged else 'diverges'} over {ev.duration:g} s "
        f"(max error after {ev.convergence_time:g} s: {fmt(a.max_after)} rad)."
    )


def _better(k: str) -> Any:
    def sentence(ev: RobotSimulationEvidence, rules: ClaimRules) -> str:
        ea, eb = getattr(ev, f"assc_{k}").max_after, getattr(ev, f"asc_{k}").max_after
        if ea is None or eb is None:
            return "a run ended before the convergence time"
        return f"max ||e|| after {ev.convergence_time:g} s: ASSC {ea:.3g} rad, ASC {eb:.3g} rad"

    return sentence


def beta_condition(ev: Any, rules: ClaimRules) -> str:
    return (
        f"eps_m >= {ev.eps_m:.3g} N m (sampled), b_d = {ev.b_d:.3g} N m, so beta must reach "
        f"{ev.beta_proof:.3g} N m; the fuzzy beta reaches {ev.beta_range[1]:.3g} N m."
    )


def _decrease(tag: str) -> Any:
    def sentence(ev: Any, rules: ClaimRules) -> str:
        worst = ev.refined_dLdt_proof if tag == "proof_beta" else ev.refined_dLdt_fuzzy
        return (
            f"eta1 = {ev.eta1:.3g}, eta2 = {ev.eta2:.3g}; largest dL/dt found outside the bounds "
            f"{worst:.3g} W ({ev.samples} random states, then Powell's method from the worst)"
        )

    return sentence


SENTENCES = {
    "beyond.*.bounded": bounded,
    "beyond.*.better_than_asc_paper_gains": _better("paper"),
    "beyond.*.better_than_asc_scaled_gains": _better("scaled"),
    "beyond.*.beta_condition": beta_condition,
    "beyond.*.decrease_proof_beta": _decrease("proof_beta"),
    "beyond.*.decrease_fuzzy_beta": _decrease("fuzzy_beta"),
}
