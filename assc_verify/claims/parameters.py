"""The claims on the paper's parameter table (after eq. 18): a rigid body, of solid links, of the Scorbot's size.

:func:`measure` runs :func:`assc_verify.robots.scorbot.validate.validate_params` (Pinocchio's regressor fit, the
consistency of every realisation of the table, the rotor inertias it leaves room for, links inside an
envelope of the Scorbot's size); :func:`evidence` is what the three claims read (a
:class:`ParameterEvidence`).  Each claim is declared below with its rule.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from assc_verify.claims.core import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.claims.rules import ClaimRules


@dataclass(frozen=True)
class ParameterEvidence:
    """What the parameter claims read.

    Attributes:
        regressor_residual: relative residual of the regressor fit of the closed form's torques.
        rank, n_parameters: identifiable inertial parameters, of how many.
        consistency_outcome, consistency_meaning: the consistency of the family of realisations, and what it
            means; strictly_feasible: whether some realisation is strictly physically consistent.
        gear_ratio: the gearboxes' ratio; max_rotor_base, max_rotor_shoulder, max_rotor_elbow: the largest rotor
            inertia [kg m^2] the table leaves room for at each motor (None where none).
        envelope_radius, envelope_extension: the assumed envelope of the links [m].
        envelope_feasible: whether links inside it reproduce the table.
        kappa_mismatch: the closest table's relative mismatch per kappa1..7.
        smallest_scale, smallest_radius: the smallest envelope that realises the table (its scale and radius
            [m]), or None with ``smallest_note``.
        validation: the whole result of ``validate_params`` (for the report's tables).
    """

    regressor_residual: float
    rank: int
    n_parameters: int
    consistency_outcome: str
    consistency_meaning: str
    strictly_feasible: bool
    gear_ratio: float
    max_rotor_base: float
    max_rotor_shoulder: float | None
    max_rotor_elbow: float | None
    envelope_radius: float
    envelope_extension: float
    envelope_feasible: bool
    kappa_mismatch: tuple[float, ...]
    smallest_scale: float | None
    smallest_radius: float | None
    smallest_note: str
    validation: Mapping[str, Any]


def from_validation(v: Mapping[str, Any]) -> ParameterEvidence:
    """The Evidence in a result of ``validate_params``."""
    c, r, env, sm = v["consistency"], v["rotor_inertia_range"], v["envelope"], v["smallest_envelope"]
    scale = sm.get("scale")
    return ParameterEvidence(
        regressor_residual=float(v["regressor_residual"]),
        rank=int(v["rank"]),
        n_parameters=int(v["n_parameters"]),
        consistency_outcome=c["outcome"],
        consistency_meaning=c["meaning"],
        strictly_feasible=bool(c["strictly_feasible"]),
        gear_ratio=float(r["gear_ratio"]),
        max_rotor_base=r["base_yaw"]["max_rotor_kg_m2"],
        max_rotor_shoulder=r["shoulder"]["max_rotor_kg_m2"],
        max_rotor_elbow=r["elbow"]["max_rotor_kg_m2"],
        envelope_radius=float(env["radius"]),
        envelope_extension=float(env["extension"]),
        envelope_feasible=bool(v["envelope_feasible"]),
        kappa_mismatch=tuple(float(m) for m in v["kappa_mismatch"]),
        smallest_scale=None if scale is None else float(scale),
        smallest_radius=None if scale is None else float(sm["envelope"]["radius"]),
        smallest_note=str(sm.get("note", "")),
        validation=v,
    )


def evidence(inputs: Any = None, robot: Any = None, *, seed: int = 0, workers: int | None = None) -> ParameterEvidence:
    """The parameter table validated on ``robot`` (default the paper's); ``inputs`` must be None."""
    from assc_verify.robots.scorbot.validate import validate_params

    if inputs is not None:
        from assc_verify.errors import OptionError

        raise OptionError("inputs", inputs, "the parameter claims are judged on the printed table")
    return from_validation(validate_params(seed=seed, robot=robot, workers=workers))


def _rigid_body(ev: ParameterEvidence, rules: ClaimRules) -> Judgement:
    """The regressor of the URDF's structure fits the table's torques to 1e-9 relative."""
    return Judgement(CONFIRMED if ev.regressor_residual < 1e-9 else REFUTED)


def _solid(ev: ParameterEvidence, rules: ClaimRules) -> Judgement:
    """Some mass distribution that reproduces the table is strictly physically consistent."""
    return Judgement(CONFIRMED if ev.strictly_feasible else REFUTED)


def _envelope(ev: ParameterEvidence, rules: ClaimRules) -> Judgement:
    """Links inside the assumed envelope reproduce the table."""
    return Judgement(CONFIRMED if ev.envelope_feasible else REFUTED)


CLAIMS = (
    ClaimSpec(
        "params.rigid_body",
        "kappa1 = kappa4 = kappa7 = 0.006, kappa2 = 0.002, kappa3 = kappa5 = kappa6 = 0.011",
        "Sec. 3, after eq. (18)",
        (),
        _rigid_body,
    ),
    ClaimSpec(
        "params.solid_links",
        "Consider a Scorbot-ER robot manipulator ... The matrices of the dynamic equations are (18)",
        "Sec. 3",
        (),
        _solid,
    ),
    ClaimSpec(
        "params.envelope",
        "Consider a Scorbot-ER robot manipulator [27] ... a2 = 0.222 m, a3 = 0.222 m",
        "Sec. 3",
        ("envelope.radius", "envelope.extension", "envelope.base_radius"),
        _envelope,
    ),
)

PART = Part(
    "params",
    "the paper's parameter table: a rigid body, solid links, the Scorbot's size",
    CLAIMS,
    evidence,
    sweepable=False,
    cost="regressor fit, consistency scan, rotor inertias and envelope searches, about 6 s",
)


@dataclass(frozen=True)
class ParameterStudy:
    """What the report's parameter section shows: the Evidence (None on a robot without a printed parameter
    table, :func:`applies`) and the audit of the URDF's links (:func:`assc_verify.model.audit.audit_urdf`)."""

    evidence: ParameterEvidence | None
    audit: Any


def applies(robot: Any) -> bool:
    """Whether the robot's dynamics model is the paper's printed table (eq. 18's kappas, the Scorbot plug-in's
    model): the parameter claims ask whether that table is a rigid body; a robot whose model is its URDF's rigid
    bodies has no table to ask it of."""
    from assc_verify.robots.scorbot.dynamics import PaperDynamics

    return isinstance(getattr(robot, "dynamics", None), PaperDynamics)


def measure(robot: Any, *, seed: int = 0, workers: int | None = None, progress: Any = None) -> ParameterStudy:
    """The table validated (where the robot has one, :func:`applies`) and the robot's URDF audited."""
    from assc_verify.model.audit import audit_urdf

    if not applies(robot):
        if progress is not None:
            progress(f"  {robot.name}: no printed parameter table (its model is its URDF's); the URDF's audit")
        return ParameterStudy(None, audit_urdf(robot.source))
    if progress is not None:
        progress("  regressor fit, consistency of the family of realisations, rotor inertias, URDF audit")
    return ParameterStudy(evidence(None, robot, seed=seed, workers=workers), audit_urdf(robot.source))
