"""A claim of your own, in one file: the evidence it reads, its rule, its declaration.

``assc-verify claims --part docs/examples/your_own_claim.py:PART`` lists it beside the paper's claims;
``assc-verify report --part ...`` judges it in a section of its own (and in the claims table and results.json);
``assc-verify robustness --part ... --claims 'toy.*'`` re-judges it over the plausible range of ``model.g``.

The claim: the shoulder's gravity torque coefficient of eq. (18), kappa1 g (the largest torque gravity puts on
the shoulder, with the arm horizontal), stays below 0.1 N m.
"""

from dataclasses import dataclass

from assc_verify.claims import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part


@dataclass(frozen=True)
class ShoulderGravity:
    """What the claim reads: kappa1 g [N m]."""

    torque: float


def evidence(inputs, robot=None, *, seed=0):
    """kappa1 g from the assumed values (the printed kappa1, the assumed g)."""
    p = inputs.paper()
    return ShoulderGravity(p.kappa1 * p.g)


def below_a_tenth(ev, rules):
    """Confirmed when kappa1 g < 0.1 N m; the margin is how far below, in N m."""
    return Judgement(CONFIRMED if ev.torque < 0.1 else REFUTED, 0.1 - ev.torque)


PART = Part(
    "toy",
    "a claim of your own: the shoulder's gravity torque",
    (
        ClaimSpec(
            "toy.shoulder_gravity", "kappa1 g < 0.1 N m", "your own reading of eq. (18)", ("model.g",), below_a_tenth
        ),
    ),
    evidence,
)
