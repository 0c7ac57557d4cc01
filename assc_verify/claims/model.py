"""The model claims (eq. 18, Properties 1 and 2): the closed form against the rigid-body dynamics of a URDF.

:func:`evidence` cross-checks eq. (18) with the kappas of the inputs against Pinocchio's dynamics of a URDF: the
robot's (the report's, or a user's ``--urdf``), or without a robot one realised from the inputs (kappas,
realisation choices, joint limits) with Pinocchio's gravity set to the inputs' ``model.g``, so that a sweep
checks that no free choice of the realisation, and no plausible velocity box, changes a verdict.  With
``certify`` it also certifies Property 1's constants by interval branch and bound.  Each claim is declared below
with its rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from assc_verify.claims.assumptions import Inputs
from assc_verify.claims.core import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.claims.rules import ClaimRules
from assc_verify.errors import OptionError
from assc_verify.model.crosscheck import CrossCheckResult

REALISATION = (
    "model.g",
    "realisation.lc2",
    "realisation.lc3",
    "realisation.sigma_yy2",
    "realisation.sigma_yy3",
    "realisation.m1",
    "realisation.c1z",
)
"""What the URDF realised from the kappas depends on, besides the kappas."""


CORIOLIS_BOXES = 5000
"""Box budget of each of c_C's two searches: over the joints and the sphere of rates (about 4 s; its own gap is about
a third, the bound first order), and over the joints alone (the unfolding, closed to 0.2 % in about 1,200 boxes);
the bracket's gap is about a fifth."""

CERTIFY_RTOL = 0.002
"""The relative gap at which the certified brackets of m_min, m_max and b_G stop (0.2 %: about 210, 80 and 25
boxes on the paper's robot, a quarter of a second in all)."""

OTHER_ROBOT_BOXES = (1000, 500)
"""Box budgets of another robot's certified Property 1 in the report: m_min, m_max and b_G each, and each of c_C's
two searches (the sphere's box has 2n - 1 sides, the unfolding's n).  A two-joint arm closes its brackets well
within them; on six or seven joints they stay open (about 26 s on the UR5, the brackets and boxes said), and
``certify_property1`` takes a larger budget."""


@dataclass(frozen=True)
class ModelEvidence:
    """What the model claims' rules read.

    Attributes:
        crosscheck: eq. (18) against the URDF (:func:`assc_verify.model.crosscheck.crosscheck`): the terms'
            errors, symmetry, definiteness, skew-symmetry, Christoffel and gravity checks, Property 1's searched
            constants.
        certified: Property 1's certified brackets over the same joint box
            (:func:`assc_verify.certify.property1.certify_property1`), or None where not certified.
        uncertified: why Property 1 was not certified where it was asked for (a model with an operation that has
            no interval form), else "".
    """

    crosscheck: CrossCheckResult
    certified: Any = None
    uncertified: str = ""


def realised_model(inputs: Inputs | None = None) -> Any:
    """The Pinocchio model of the URDF realised from the inputs."""
    from assc_verify.robots.scorbot.urdf import realised_model as realise_urdf

    inputs = inputs or Inputs()
    return realise_urdf(inputs.paper(), inputs.realisation(), inputs.joint_limits())


def evidence(
    inputs: Inputs | None = None, robot: Any = None, *, seed: int = 0, samples: int = 1000, certify: bool = False
) -> ModelEvidence:
    """Cross-check the robot's closed form at ``samples`` seeded states of the joint box (and certify Property 1
    with ``certify``: to :data:`CERTIFY_RTOL` on the paper's robot, within :data:`OTHER_ROBOT_BOXES` on another;
    a model with an operation that has no interval form is not certified, and ``uncertified`` says why).

    Args:
        inputs: the assumed values (the kappas, and without a robot the realisation).
        robot: the robot whose URDF its closed form is checked against: on the paper's robot eq. (18), with the
            robot's own table unless the inputs move the kappas; on any other robot its own dynamics model
            (:class:`~assc_verify.model.dynamics_form.DynamicsClosedForm`, exact derivatives by CasADi); None
            realises a URDF from the inputs and checks eq. (18) against it.
    """
    from assc_verify.model.crosscheck import crosscheck
    from assc_verify.robots.scorbot.dynamics import PaperDynamics
    from assc_verify.robots.scorbot.eq18_check import Eq18Model
    from assc_verify.robots.scorbot.robot import paper_params, scorbot

    inputs = inputs or Inputs()
    if robot is None:
        params = inputs.paper()
        urdf = realised_model(inputs)
        if certify:
            robot = scorbot(params=params)
        form: Any = Eq18Model(params)
    elif isinstance(robot.dynamics, PaperDynamics):  # the robot's own table, unless the inputs move the kappas
        params = inputs.paper() if any(k.startswith("model.") for k in inputs.values) else paper_params(robot)
        urdf, form = robot.rigid_body, Eq18Model(params)
    else:  # another robot: its own dynamics model is the closed form asked the same questions
        from assc_verify.model.dynamics_form import DynamicsClosedForm

        urdf, form = robot.rigid_body, DynamicsClosedForm(robot)
    cc = crosscheck(urdf, form, samples=samples, seed=seed)
    if not certify:
        return ModelEvidence(cc)
    from assc_verify.certify.property1 import certify_property1

    budget: dict[str, Any]
    if isinstance(form, Eq18Model):  # the paper's robot: the default box budget, c_C's its own
        budget = {"coriolis_boxes": CORIOLIS_BOXES}
    else:
        budget = dict(zip(("max_boxes", "coriolis_boxes"), OTHER_ROBOT_BOXES, strict=True))
    try:
        cert = certify_property1(robot, cc.q_lower, cc.q_upper, rtol=CERTIFY_RTOL, **budget)
    except OptionError as exc:  # an operation of the robot's model without an interval form: said, not raised
        return ModelEvidence(cc, None, exc.reason)
    return ModelEvidence(cc, cert)


def is_eq18(ev: ModelEvidence) -> bool:
    """Whether the closed form checked is the paper's eq. (18) (else another robot's own dynamics model)."""
    return bool(ev.crosscheck.extra.get("model") == "eq. (18)")


def _agree(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    """Every term of eq. (18) equals the URDF's within the cross-check's tolerance."""
    return Judgement(CONFIRMED if ev.crosscheck.agree else REFUTED)


def _spd(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    """M symmetric and positive definite at every sample, and its smallest eigenvalue over the box positive."""
    cc = ev.crosscheck
    spd = all(cc.symmetric.values()) and all(cc.positive_definite.values()) and cc.property1.m_min.value > 0
    return Judgement(CONFIRMED if spd else REFUTED)


def _property1_M(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    p1 = ev.crosscheck.property1
    return Judgement(CONFIRMED if 0 < p1.m_min.value <= p1.m_max.value < np.inf else REFUTED)


def coriolis_unbounded(ev: ModelEvidence) -> bool:
    """||C|| <= b_C for one constant b_C fails: C is linear in dphi and not identically zero, so it holds for
    every velocity only if C vanishes."""
    p1, tol = ev.crosscheck.property1, ev.crosscheck.tolerance
    linear = p1.homogeneity_error <= tol.bound(p1.b_C.value)
    return bool(linear and p1.c_C.value > tol.bound(p1.c_C.value))


def _property1_C(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    return Judgement(REFUTED if coriolis_unbounded(ev) else CONFIRMED)


def _property1_G(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    return Judgement(CONFIRMED if np.isfinite(ev.crosscheck.property1.b_G.value) else REFUTED)


def _property2(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    return Judgement(CONFIRMED if ev.crosscheck.skew_paper.holds else REFUTED)


def _christoffel(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    return Judgement(CONFIRMED if ev.crosscheck.christoffel_paper.holds else REFUTED)


def _potential(ev: ModelEvidence, rules: ClaimRules) -> Judgement:
    return Judgement(CONFIRMED if ev.crosscheck.gravity.is_gradient else REFUTED)


CLAIMS = (
    ClaimSpec(
        "model.eq18_rigid_body",
        "The matrices of the dynamic equations are, (18) ... Consider a Scorbot-ER robot manipulator",
        "Sec. 3, eq. (18)",
        (*REALISATION, "joint_limits.velocity"),
        _agree,
        "errors",
    ),
    ClaimSpec(
        "model.M_spd",
        "the symmetric and positive definite inertia matrix",
        "Sec. 2.1, eq. (1)",
        REALISATION,
        _spd,
        "landscape",
    ),
    ClaimSpec(
        "model.property1_M", "m_min <= ||M(phi)|| <= m_max", "Sec. 2.1, Property 1", (), _property1_M, "landscape"
    ),
    ClaimSpec(
        "model.property1_C",
        "||C(phi, dphi)|| <= b_C, where ... b_C ... positive constants",
        "Sec. 2.1, Property 1",
        ("joint_limits.velocity",),
        _property1_C,
    ),
    ClaimSpec("model.property1_G", "||G(phi)|| <= b_G", "Sec. 2.1, Property 1", ("model.g",), _property1_G),
    ClaimSpec(
        "model.property2",
        "dM/dt - 2C is skew symmetric, i.e., x^T (dM/dt - 2C) x = 0",
        "Sec. 2.1, Property 2",
        ("joint_limits.velocity",),
        _property2,
        "skew",
    ),
    ClaimSpec(
        "model.C_christoffel",
        "C(phi, dphi) ... the Coriolis-centripetal matrix",
        "Sec. 2.1; eq. (18)",
        ("joint_limits.velocity",),
        _christoffel,
    ),
    ClaimSpec("model.G_potential", "G(phi) ... gravity vector", "Sec. 2.1; eq. (18)", REALISATION, _potential),
)

PART = Part(
    "model",
    "eq. (18) against the rigid-body dynamics of a URDF, Properties 1 and 2",
    CLAIMS,
    evidence,
    (("samples", 500),),
    kappas=True,
    cost="a URDF realised and cross-checked, about 0.3 s",
)


# ----------------------------------------------------------------------------- what the report shows besides
MUJOCO_ROBOTS = ("scorbot", "two_link_planar", "ur5", "panda")
"""Robots the report cross-checks in MuJoCo: the paper's, the worked example and two from example-robot-data."""


@dataclass(frozen=True)
class ModelStudy:
    """What the report's model section shows: the claims' Evidence and what it draws and tabulates.

    Attributes:
        evidence: the model claims' evidence (cross-check and certified Property 1).
        params: eq. (18)'s table checked (None on another robot).
        skew_path: dM/dt - 2C along a path (:func:`assc_verify.robots.scorbot.eq18_check.skew_along_path`).
        landscape: the eigenvalues of M over (q2, q3) (:func:`assc_verify.robots.scorbot.bounds.eigen_landscape`).
        links: the URDF's links realised from the kappas, each with its smallest pseudo-inertia eigenvalue.
        mujoco: robot name -> (robot, MuJoCo's cross-check), or None where MuJoCo is not installed.
    """

    evidence: ModelEvidence
    params: Any
    skew_path: Any
    landscape: Any
    links: tuple[tuple[Any, float], ...]
    mujoco: dict[str, tuple[Any, Any]] | None


def measure(robot: Any, *, samples: int, seed: int = 0, progress: Any = None) -> ModelStudy:
    """The model claims' evidence on ``robot`` and the report's figures' and tables' data.

    On the paper's robot (eq. (18), its plug-in's closed form): Property 1 certified, the skew-symmetry along a
    path, M's eigenvalue landscape over (q2, q3), the links realised from the kappas and MuJoCo on the library's
    robots.  On any other robot: the same claims asked of its own dynamics model, Property 1 certified within the
    box budgets of :data:`OTHER_ROBOT_BOXES`, and MuJoCo on the robot itself; ``params``, ``skew_path`` and
    ``landscape`` are then None and ``links`` empty.
    """
    from assc_verify.robots.scorbot.bounds import eigen_landscape
    from assc_verify.robots.scorbot.dynamics import PaperDynamics
    from assc_verify.robots.scorbot.eq18_check import skew_along_path
    from assc_verify.robots.scorbot.realisation import realise
    from assc_verify.robots.scorbot.robot import paper_params

    say = progress or (lambda _msg: None)
    if not isinstance(robot.dynamics, PaperDynamics):
        boxes, coriolis = OTHER_ROBOT_BOXES
        say(
            f"  {robot.name}: its dynamics model against the URDF (Pinocchio) at {samples} samples, exact "
            f"derivatives; Property 1 certified (branch and bound, up to {boxes} boxes per constant, {coriolis} "
            "for c_C)"
        )
        ev = evidence(None, robot, samples=samples, seed=seed, certify=True)
        say("  MuJoCo as a third engine (when installed)")
        return ModelStudy(ev, None, None, None, (), mujoco_checks(robot, seed, names=(robot.name,)))
    params = paper_params(robot)  # the paper's robot: eq. (18) with its parameter table
    say(
        f"  cross-checking eq. (18) against the URDF at {samples} samples; Property 1 certified: branch and "
        "bound on interval matrices (m_min, m_max) and on ||G||^2"
    )
    ev = evidence(None, robot, samples=samples, seed=seed, certify=True)
    cc = ev.crosscheck
    say(f"  cross-check done in {cc.wall_time_s:.2f} s; skew-symmetry along a path; eigenvalue landscape")
    sp = skew_along_path(robot.rigid_body, params)
    land = eigen_landscape(params, np.array(cc.q_lower), np.array(cc.q_upper))
    links = tuple((link, float(np.linalg.eigvalsh(link.pseudo_inertia)[0])) for link in realise(params))
    say("  MuJoCo as a third engine (when installed)")
    return ModelStudy(ev, params, sp, land, links, mujoco_checks(robot, seed))


def mujoco_checks(
    robot: Any, seed: int = 0, names: tuple[str, ...] = MUJOCO_ROBOTS
) -> dict[str, tuple[Any, Any]] | None:
    """MuJoCo's M and bias forces against Pinocchio's and each robot's own model on ``names`` (default
    :data:`MUJOCO_ROBOTS`; ``"scorbot"`` and ``robot.name`` are ``robot`` itself), at 200 random states each;
    None where MuJoCo is not installed.  A robot MuJoCo refuses is given as (robot, the reason) instead."""
    from assc_verify.errors import EngineRefusedError
    from assc_verify.model import mujoco_check
    from assc_verify.model.urdf_io import library_urdf
    from assc_verify.robot import load_robot

    if not mujoco_check.available():
        return None
    out: dict[str, tuple[Any, Any]] = {}
    for name in names:
        if name in ("scorbot", robot.name):
            r = robot
        elif name == "two_link_planar":
            r = load_robot(library_urdf("two_link_planar.urdf"))
        else:
            r = load_robot(name)
        try:
            out[name] = (r, mujoco_check.mujoco_crosscheck(r, samples=200, seed=seed))
        except EngineRefusedError as exc:  # a finding about the model, said in the section
            out[name] = (r, str(exc))
    return out
