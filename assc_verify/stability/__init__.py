"""Stability verification of Sec. 2.4: UUB constants, the exact Lyapunov derivative, searches, sampled-data limit."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from assc_verify.certify.bnb import BoundResult
from assc_verify.errors import ArgumentTypeError, OptionError, ResourceError
from assc_verify.robot import Robot
from assc_verify.stability.certified import EPS_BOXES, CertifiedUUB, certify_uub
from assc_verify.stability.constants import Domain, UUBConstants, uub_constants
from assc_verify.stability.horizon import LongHorizon, long_horizon
from assc_verify.stability.lyapunov import ClosedLoop
from assc_verify.stability.sampled import SampledLimit, sampled_limit
from assc_verify.stability.search import (
    Counterexample,
    EquationCheck,
    corrected_eta1,
    derivation_checks,
    find_counterexample,
)

__all__ = [
    "CertifiedUUB",
    "ClosedLoop",
    "Counterexample",
    "Domain",
    "EquationCheck",
    "LongHorizon",
    "SampledLimit",
    "StabilityResult",
    "UUBConstants",
    "analyse",
    "certify_uub",
    "corrected_eta1",
    "derivation_checks",
    "find_counterexample",
    "long_horizon",
    "sampled_limit",
    "uub_constants",
]


@dataclass(frozen=True)
class StabilityResult:
    """Everything :func:`analyse` found; :meth:`to_dict` is ``assc-verify stability --json``."""

    constants: UUBConstants
    counterexample_paper: Counterexample | None
    counterexample_fuzzy: Counterexample | None
    counterexample_fuzzy_s_branch: Counterexample | None
    corrected_eta1: float
    corrected_counterexample: Counterexample | None
    corrected_counterexample_proof: Counterexample | None
    equations: dict[str, EquationCheck]
    sampled: dict[str, SampledLimit] | None
    examples: int
    seed: int
    wall_time_s: float
    horizon: LongHorizon | None = None
    certified: CertifiedUUB | None = None
    robot: tuple[str, str, int] = ("", "", 0)
    """The robot analysed: its name, its model's digest and its joint count."""

    @property
    def paper_claim_holds(self) -> bool:
        """3a: dL/dt < 0 when ||s|| > eta1 or ||W~|| > eta2, with beta = eps_m + b_d."""
        return self.counterexample_paper is None

    @property
    def fuzzy_beta_claim_holds(self) -> bool:
        """3b: the same claim for the controller the paper runs (fuzzy beta)."""
        return self.counterexample_fuzzy is None and self.counterexample_fuzzy_s_branch is None

    def to_dict(self) -> dict[str, Any]:
        """The stability analysis as results.json writes it."""
        c = self.constants
        first = self.counterexample_paper or self.counterexample_fuzzy_s_branch or self.counterexample_fuzzy
        ce = lambda x: None if x is None else x.to_dict()  # noqa: E731
        return {
            "Wm": c.Wm,
            "eps_m": c.eps_m,
            "b_d": c.b_d,
            "beta_proof": c.beta_proof,
            "beta_range": list(c.beta_range),
            "eta1": c.eta1,
            "eta2": c.eta2,
            "paper_claim_holds": self.paper_claim_holds,
            "fuzzy_beta_claim_holds": self.fuzzy_beta_claim_holds,
            "counterexample": ce(first),
            "counterexamples": {
                "paper": ce(self.counterexample_paper),
                "fuzzy": ce(self.counterexample_fuzzy),
                "fuzzy_s_branch": ce(self.counterexample_fuzzy_s_branch),
            },
            "corrected_eta1": self.corrected_eta1,
            "corrected_claim_holds": self.corrected_counterexample is None,
            "corrected_claim_holds_proof_beta": self.corrected_counterexample_proof is None,
            "equations": {k: v.holds_as_printed for k, v in self.equations.items()},
            "equation_checks": {k: v.to_dict() for k, v in self.equations.items()},
            "max_stable_sample_time_s": None
            if self.sampled is None
            else {k: v.simulation for k, v in self.sampled.items()},
            "max_stable_sample_time_linearised_s": None
            if self.sampled is None
            else {k: v.linearised for k, v in self.sampled.items()},
            "sampled": None if self.sampled is None else {k: v.to_dict() for k, v in self.sampled.items()},
            "long_horizon": None if self.horizon is None else self.horizon.to_dict(),
            "certified": None if self.certified is None else self.certified.to_dict(),
            "constants": c.to_dict(),
            "examples": self.examples,
            "seed": self.seed,
            "wall_time_s": self.wall_time_s,
            "robot": {"name": self.robot[0], "digest": self.robot[1], "joints": self.robot[2]},
        }


SAMPLED_CONTROLLERS = ("assc", "asc")
"""The laws whose sampled-data limit the verification computes."""

SAMPLED_HORIZON = 1.5
"""Horizon of each bisection run [s]."""

MAX_EXAMPLES = 1_000_000
"""hypothesis examples a search may take (about an hour for the three searches)."""


def analyse(
    *,
    robot: Robot,
    examples: int = 300,
    seed: int = 0,
    sampled: bool = True,
    domain: Domain | None = None,
    progress: Callable[[str], None] | None = None,
    limits: dict[str, Any] | None = None,
    horizon: LongHorizon | None = None,
    certify: bool = False,
    certified_eps: list[BoundResult] | None = None,
    certify_boxes: int = EPS_BOXES,
) -> StabilityResult:
    """Run the whole stability verification (constants, searches, derivation checks, sampled-data limit) of ASSC
    on ``robot`` (the paper's Scorbot-ER in the paper's report).

    ``limits``: the sampled-data limits of ASSC and ASC already computed (``{"assc": sampled_limit("assc",
    horizon=1.5), "asc": ...}``, as the report does on another core); None computes them here.
    ``horizon``: the weights over a long horizon (:func:`long_horizon`), computed elsewhere as the report does;
    None leaves them out.
    ``certify``: also certify the constants and the corrected bound (:mod:`assc_verify.stability.certified`),
    with ``certify_boxes`` boxes for eps_m; ``certified_eps``: eps_m's brackets over slices of t computed
    elsewhere (as the report's jobs do), which implies ``certify``.
    """
    if isinstance(examples, bool) or not isinstance(examples, int) or examples < 1:
        raise OptionError("examples", examples, "must be an integer >= 1")
    if examples > MAX_EXAMPLES:
        raise ResourceError(
            "examples", examples, f"at most {MAX_EXAMPLES:,} per search (three searches of ~1 ms per example)"
        )
    if domain is not None and not isinstance(domain, Domain):
        raise ArgumentTypeError("domain", domain, "a Domain (or None for the default)")
    if horizon is not None and not isinstance(horizon, LongHorizon):
        raise ArgumentTypeError("horizon", horizon, "a LongHorizon (stability.long_horizon) or None")
    if certified_eps is not None and (
        not isinstance(certified_eps, list) or not all(isinstance(r, BoundResult) for r in certified_eps)
    ):
        raise ArgumentTypeError(
            "certified_eps", certified_eps, "a list of BoundResult (stability.certified.certify_eps)"
        )
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    say("  building the exact closed loop (CasADi, compiled) and the UUB constants")
    loop = ClosedLoop(robot=robot)
    c = uub_constants(loop, domain, seed=seed)
    say(f"  searching for counterexamples with hypothesis ({examples} examples per search)")
    kw: dict[str, Any] = {"examples": examples, "seed": seed, "domain": domain}
    paper = find_counterexample(loop, c, beta=c.beta_proof, region="paper", **kw)
    fuzzy = find_counterexample(loop, c, beta=None, region="paper", **kw)
    fuzzy_s = find_counterexample(loop, c, beta=None, region="corrected", eta1=c.eta1, **kw)
    eta1c = corrected_eta1(c, c.beta_range[0])
    corrected = find_counterexample(loop, c, beta=None, region="corrected", eta1=eta1c, **kw)
    corrected_proof = find_counterexample(loop, c, beta=c.beta_proof, region="corrected", eta1=c.eta1, **kw)
    say("  checking eqs. (4), (10), (14), (15) at random states")
    eqs = derivation_checks(loop, c, seed=seed)  # on the constants' domain
    if limits is not None:
        if not isinstance(limits, dict) or set(limits) != set(SAMPLED_CONTROLLERS):
            raise ArgumentTypeError("limits", limits, f"a dict of SampledLimit for {', '.join(SAMPLED_CONTROLLERS)}")
        if not sampled:
            raise OptionError("limits", "given", "sampled=False leaves the sampled-data limit out")
    elif sampled:
        say(
            "  sampled-data limit: bisection on compiled-engine runs (its ends rerun on the reference engine) and "
            "linearised eigenvalues (ASSC, ASC)"
        )
        limits = {name: sampled_limit(name, horizon=SAMPLED_HORIZON, robot=robot) for name in SAMPLED_CONTROLLERS}
    cert = None
    if certify or certified_eps is not None:
        say(
            "  certifying eps_m, the skew-symmetry slack and the corrected bound (interval branch and bound), and "
            "a box of counterexamples around the search's"
        )
        cert = certify_uub(
            loop, c, eps=certified_eps, counterexample=fuzzy_s, max_boxes=certify_boxes, progress=progress is not None
        )
    return StabilityResult(
        c, paper, fuzzy, fuzzy_s, eta1c, corrected, corrected_proof, eqs, limits, examples, seed,
        time.perf_counter() - t0, horizon, cert, (robot.name, robot.digest, robot.n),
    )  # fmt: skip
