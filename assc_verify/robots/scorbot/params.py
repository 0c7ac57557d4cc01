"""The paper's robot's parameter bundles: the eq. (18) table, the joint limits and the realisation's choices.

Each field carries its unit, its provenance and its plausible range (:func:`assc_verify.params.param_field`);
the generic machinery (provenance tags, plausible ranges, the report's table rows) is :mod:`assc_verify.params`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import ParameterError
from assc_verify.params import Plausible, param_field, register_bundle, validate_bundle


@dataclass(frozen=True)
class PaperParameters:
    """Geometry, dynamic parameters and gravity of the paper's Scorbot-ER model.

    The paper writes the geometry as a1, ae, a2, a3 in Section 3 and uses
    l_e and l_2 in eq. (18); the library reads l_e = ae and l_2 = a2.
    """

    a1: float = param_field(0.35, "m", "paper", "Sec. 3", "shoulder height above the base")
    ae: float = param_field(0.025, "m", "paper", "Sec. 3", "shoulder offset from the base axis (l_e in eq. 18)")
    a2: float = param_field(0.222, "m", "paper", "Sec. 3", "upper-arm length (l_2 in eq. 18)")
    a3: float = param_field(0.222, "m", "paper", "Sec. 3", "forearm length, shoulder-side elbow to wrist point")
    kappa1: float = param_field(
        0.006, "kg m", "paper", "after eq. (18)", "first moment of links 2+3 about the shoulder"
    )
    kappa2: float = param_field(0.002, "kg m", "paper", "after eq. (18)", "first moment of link 3 about the elbow")
    kappa3: float = param_field(0.011, "kg m^2", "paper", "after eq. (18)", "cos(2 phi2) coefficient of M11 (x2)")
    kappa4: float = param_field(0.006, "kg m^2", "paper", "after eq. (18)", "cos(2 phi3) coefficient of M11 (x2)")
    kappa5: float = param_field(0.011, "kg m^2", "paper", "after eq. (18)", "constant part of M11")
    kappa6: float = param_field(0.011, "kg m^2", "paper", "after eq. (18)", "M22, shoulder inertia")
    kappa7: float = param_field(0.006, "kg m^2", "paper", "after eq. (18)", "M33, forearm inertia about the elbow")
    kappa8: float = param_field(0.52, "N m s/rad", "paper", "after eq. (18)", "viscous friction, joint 1")
    kappa9: float = param_field(0.52, "N m s/rad", "paper", "after eq. (18)", "viscous friction, joint 2")
    kappa10: float = param_field(0.52, "N m s/rad", "paper", "after eq. (18)", "viscous friction, joint 3 (on dphi3)")
    kappa11: float = param_field(0.019, "N m", "paper", "after eq. (18)", "Coulomb friction, joint 1")
    kappa12: float = param_field(0.018, "N m", "paper", "after eq. (18)", "Coulomb friction, joint 2")
    kappa13: float = param_field(0.018, "N m", "paper", "after eq. (18)", "Coulomb friction, joint 3 (on dphi3)")
    g: float = param_field(
        9.81,
        "m/s^2",
        "assumed",
        "docs/assumptions.md#gravity",
        "gravitational acceleration, along -z",
        plausible=Plausible(9.78, 9.83, "linear", "standard gravity from the equator to the poles"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)

    def kappa(self) -> NDArray[np.float64]:
        """kappa1..kappa13 as an array of shape (13,) (index 0 is kappa1)."""
        return np.array([getattr(self, f"kappa{i}") for i in range(1, 14)], dtype=float)

    def as_vector(self) -> NDArray[np.float64]:
        """All fields in declaration order, shape (18,): the symbolic model's parameter input."""
        return np.array([getattr(self, f.name) for f in dataclasses.fields(self)], dtype=float)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the fields in the order of :meth:`as_vector`."""
        return tuple(f.name for f in dataclasses.fields(cls))


@dataclass(frozen=True)
class JointLimits:
    """Joint ranges and rate limits of the URDF's joints q (relative angles).

    The ranges are the Scorbot-ER specification table's axis ranges (base 310
    degrees, shoulder +130/-35 degrees, elbow +/-130 degrees).  Which physical
    pose the manual's zero is, is not given there; the library puts the zero of
    the shoulder at the horizontal upper arm and of the elbow at a straight arm
    (``assumed``, see docs/assumptions.md, "Joint limits").
    """

    q1_lower: float = param_field(
        math.radians(-155.0), "rad", "manual", "axis 1 range 310 deg", "base yaw, lower", positive=False
    )
    q1_upper: float = param_field(math.radians(155.0), "rad", "manual", "axis 1 range 310 deg", "base yaw, upper")
    q2_lower: float = param_field(
        math.radians(-35.0), "rad", "manual", "axis 2 range +130/-35 deg", "shoulder, lower", positive=False
    )
    q2_upper: float = param_field(math.radians(130.0), "rad", "manual", "axis 2 range +130/-35 deg", "shoulder, upper")
    q3_lower: float = param_field(
        math.radians(-130.0), "rad", "manual", "axis 3 range +/-130 deg", "elbow (relative), lower", positive=False
    )
    q3_upper: float = param_field(
        math.radians(130.0), "rad", "manual", "axis 3 range +/-130 deg", "elbow (relative), upper"
    )
    velocity: float = param_field(
        2.0,
        "rad/s",
        "assumed",
        "docs/assumptions.md#joint-limits",
        "rate limit of every joint; the cross-check's velocity range",
        plausible=Plausible(1.0, 3.0, "log", "the Scorbot-ER's published top speeds are of this order"),
    )
    effort: float = param_field(
        5.0,
        "N m",
        "assumed",
        "docs/assumptions.md#joint-limits",
        "URDF effort attribute; not used by any check",
        plausible=Plausible(1.0, 20.0, "log", "not used by any check", swept=False),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)
        for i in (1, 2, 3):
            lo, hi = getattr(self, f"q{i}_lower"), getattr(self, f"q{i}_upper")
            if not lo < hi:
                raise ParameterError(f"q{i}_lower", lo, f"must be below q{i}_upper={hi}")

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits, shape (3,) [rad]."""
        return np.array([self.q1_lower, self.q2_lower, self.q3_lower])

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits, shape (3,) [rad]."""
        return np.array([self.q1_upper, self.q2_upper, self.q3_upper])


@dataclass(frozen=True)
class RealisationChoices:
    """The free choices that pick one rigid-body realisation of kappa1..kappa7.

    The kappas fix only some combinations of the links' masses, centres of
    mass and inertias (see :mod:`assc_verify.robots.scorbot.realisation`).  These are
    the remaining degrees of freedom.  None of them changes the dynamics the
    URDF produces, so each is ``assumed``.
    """

    lc2: float = param_field(
        0.111,
        "m",
        "assumed",
        "a2/2; docs/assumptions.md#urdf-realisation",
        "centre of mass of link 2 along the upper arm, from the shoulder",
        plausible=Plausible(0.0444, 0.1776, "linear", "0.2 to 0.8 of the 0.222 m upper arm"),
    )
    lc3: float = param_field(
        0.111,
        "m",
        "assumed",
        "a3/2; docs/assumptions.md#urdf-realisation",
        "centre of mass of link 3 along the forearm, from the elbow",
        plausible=Plausible(
            0.08, 0.1776, "linear", "to 0.8 of the forearm; below 0.074 m the table leaves link 2 a negative mass"
        ),
    )
    sigma_yy2: float = param_field(
        1e-4,
        "kg m^2",
        "assumed",
        "docs/assumptions.md#urdf-realisation",
        "second moment of link 2's mass along the joint axis",
        plausible=Plausible(1e-6, 1e-3, "log", "a thin to a 0.1 m wide link"),
    )
    sigma_yy3: float = param_field(
        1e-4,
        "kg m^2",
        "assumed",
        "docs/assumptions.md#urdf-realisation",
        "second moment of link 3's mass along the joint axis",
        plausible=Plausible(1e-6, 1e-3, "log", "a thin to a 0.1 m wide link"),
    )
    m1: float = param_field(
        1.0,
        "kg",
        "assumed",
        "docs/assumptions.md#urdf-realisation",
        "mass of the rotating base body (does not enter eq. 18)",
        plausible=Plausible(0.5, 5.0, "log", "half a kilogram to a few kilograms"),
    )
    c1z: float = param_field(
        0.175,
        "m",
        "assumed",
        "a1/2; docs/assumptions.md#urdf-realisation",
        "height of the base body's centre of mass on the yaw axis",
        plausible=Plausible(0.05, 0.3, "linear", "between the base plate and the shoulder at a1 = 0.35 m"),
    )

    def __post_init__(self) -> None:
        validate_bundle(self)


register_bundle("model", PaperParameters, "model (eq. 18)", rank=10)
register_bundle("joint_limits", JointLimits, "joint limits (URDF)", rank=20)
register_bundle("realisation", RealisationChoices, "URDF realisation", rank=30)
