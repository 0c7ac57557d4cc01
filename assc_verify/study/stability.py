"""The stability claims of Sec. 2.4 as functions of the assumed values.

Assumptions read: ``domain.e_max`` and ``domain.de_max`` (the operating domain over which the ideal
weights, eps_m and the searches are taken); the closed loop is the paper's printed model.  The
sampled-data claim (``stab.sampled``) depends on no assumed value and is not re-judged here.
"""

from __future__ import annotations

from assc_verify.study.assumptions import Inputs
from assc_verify.study.claims import Claim, stability_claims

INPUTS = ("domain.e_max", "domain.de_max")
CLAIM_IDS = ("stab.eq4", "stab.eq10", "stab.eq14", "stab.eq15", "stab.beta", "stab.uub_proof", "stab.uub_fuzzy")


def judge_stability(inputs: Inputs | None = None, *, seed: int = 0, examples: int = 40) -> list[Claim]:
    """The stability claims judged at these assumed values (searches of ``examples`` examples each)."""
    from assc_verify.stability import analyse

    inputs = inputs or Inputs()
    res = analyse(examples=examples, seed=seed, sampled=False, domain=inputs.domain())
    return [c for c in stability_claims(res.to_dict()) if c.id in CLAIM_IDS]
