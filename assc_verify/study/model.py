"""The model claims (eq. 18, Properties 1 and 2) as functions of the assumed values.

The URDF is realised from the inputs (kappas, realisation choices, joint limits) and written to a
temporary file, and Pinocchio's gravity is set to the inputs' ``model.g`` (a URDF does not carry it).
A sweep thus checks that no free choice of the realisation, and no plausible velocity box, changes a
verdict.  At the defaults the URDF is the committed ``urdf/scorbot_er.urdf``.

Assumptions read: ``model.g``, ``joint_limits.velocity``, the six ``realisation.*`` choices, and with
printing precision ``model.kappa*``.
"""

from __future__ import annotations

from assc_verify.study.assumptions import Inputs
from assc_verify.study.claims import Claim, model_claims

INPUTS = (
    "model.g",
    "joint_limits.velocity",
    "realisation.lc2",
    "realisation.lc3",
    "realisation.sigma_yy2",
    "realisation.sigma_yy3",
    "realisation.m1",
    "realisation.c1z",
)
CLAIM_IDS = (
    "model.eq18_rigid_body",
    "model.M_spd",
    "model.property1_M",
    "model.property1_C",
    "model.property1_G",
    "model.property2",
    "model.C_christoffel",
    "model.G_potential",
)


def realised_model(inputs: Inputs | None = None):
    """The Pinocchio model of the URDF realised from the inputs."""
    from assc_verify.robots.scorbot.urdf import realised_model as realise_urdf

    inputs = inputs or Inputs()
    return realise_urdf(inputs.paper(), inputs.realisation(), inputs.joint_limits())


def judge_model(inputs: Inputs | None = None, *, seed: int = 0, samples: int = 1000) -> list[Claim]:
    """The eight model claims judged at these assumed values (a pure function of its arguments)."""
    from assc_verify.model.crosscheck import crosscheck
    from assc_verify.robots.scorbot.eq18_check import Eq18Model

    inputs = inputs or Inputs()
    cc = crosscheck(realised_model(inputs), Eq18Model(inputs.paper()), samples=samples, seed=seed)
    return model_claims(cc, {})
