r"""Rigid links that realise the paper's kappa1..kappa7, and the map back.

Frames (those of ``urdf/scorbot_er.urdf``): each link's frame sits on its
joint, x along the link (upper arm from shoulder to elbow, forearm from elbow
to wrist point), y on the pitch axis, z completing the frame.  Link 1 (the
rotating body) turns about the vertical z axis.  For a link with mass m,
centre of mass c and inertia I_c about c (link frame), write

    h = m c                                    (first moment)
    S = tr(I_c)/2 * 1 - I_c + m c c^T          (second moments about the joint,
                                                S_ab = integral of a b dm)

Writing the kinetic and potential energy of the chain in the paper's absolute
angles (phi2, phi3 from the horizontal) and matching every term of eq. (18)
gives, with l_e = ae and l_2 = a2:

    kappa1 = h2x + m3 l2                      (G2 = kappa1 g cos phi2)
    kappa2 = h3x                              (G3, M23 = l2 kappa2 cos(phi3 - phi2))
    kappa3 = S2xx - S2zz + m3 l2^2            (cos 2phi2 term of M11)
    kappa4 = S3xx - S3zz                      (cos 2phi3 term of M11)
    kappa6 = S2xx + S2zz + m3 l2^2            (M22)
    kappa7 = S3xx + S3zz                      (M33)
    kappa5 = I1 + (m2 + m3) le^2 + (S2xx + S2zz)/2 + S2yy + m3 l2^2/2
                 + (S3xx + S3zz)/2 + S3yy     (constant part of M11)

where I1 is link 1's moment of inertia about the yaw axis.  Eq. (18) has no
other terms, so the structure also needs h2z = h3y = h3z = 0 and
S_xy = S_xz = S_yz = 0 for links 2 and 3 (:func:`structure_residual`).

Consequence for the paper's table: kappa3 = kappa6 and kappa4 = kappa7 force
S2zz = S3zz = 0, i.e. all of each arm link's mass lies in the plane spanned by
the link axis and the pitch axis.  Such bodies satisfy the inertia triangle
inequality with equality (Ixx + Iyy = Izz at the centre of mass): they are
physically possible, but only on the boundary of the consistent set.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import InfeasibleError
from assc_verify.model.inertial import LinkInertial
from assc_verify.robots.scorbot.params import PaperParameters, RealisationChoices

Array = NDArray[np.float64]


def kappas_from_links(link1: LinkInertial, link2: LinkInertial, link3: LinkInertial, params: PaperParameters) -> Array:
    """kappa1..kappa7 produced by three links (the map in the module docstring).

    Args:
        link1, link2, link3: base body, upper arm, forearm, in URDF link frames.
        params: supplies the geometry ae, a2.

    Returns:
        kappa1..kappa7, shape (7,) [kg m, kg m, kg m^2 x 5].
    """
    le, l2 = params.ae, params.a2
    m2, m3 = link2.mass, link3.mass
    h2, h3 = link2.first_moment, link3.first_moment
    S2, S3 = link2.second_moments, link3.second_moments
    I1 = link1.inertia[2, 2] + link1.mass * (link1.com[0] ** 2 + link1.com[1] ** 2)
    k1 = h2[0] + m3 * l2
    k2 = h3[0]
    k3 = S2[0, 0] - S2[2, 2] + m3 * l2**2
    k4 = S3[0, 0] - S3[2, 2]
    k5 = (
        I1
        + (m2 + m3) * le**2
        + 0.5 * (S2[0, 0] + S2[2, 2])
        + S2[1, 1]
        + 0.5 * m3 * l2**2
        + 0.5 * (S3[0, 0] + S3[2, 2])
        + S3[1, 1]
    )
    k6 = S2[0, 0] + S2[2, 2] + m3 * l2**2
    k7 = S3[0, 0] + S3[2, 2]
    return np.array([k1, k2, k3, k4, k5, k6, k7])


def structure_residual(link2: LinkInertial, link3: LinkInertial) -> dict[str, float]:
    """Inertial terms that eq. (18)'s structure requires to vanish.

    Returns:
        Name -> value; all zero for links that eq. (18) can describe.
    """
    h2, h3 = link2.first_moment, link3.first_moment
    S2, S3 = link2.second_moments, link3.second_moments
    return {
        "h2z": float(h2[2]),
        "h3y": float(h3[1]),
        "h3z": float(h3[2]),
        "S2xy": float(S2[0, 1]),
        "S2xz": float(S2[0, 2]),
        "S2yz": float(S2[1, 2]),
        "S3xy": float(S3[0, 1]),
        "S3xz": float(S3[0, 2]),
        "S3yz": float(S3[1, 2]),
    }


def _inertia_from_central_moments(sxx: float, syy: float, szz: float) -> Array:
    """Diagonal inertia about the centre of mass from central second moments."""
    return np.diag([syy + szz, sxx + szz, sxx + syy])


def realise(
    params: PaperParameters | None = None, choices: RealisationChoices | None = None
) -> tuple[LinkInertial, LinkInertial, LinkInertial]:
    """One rigid-body realisation of kappa1..kappa7 (the inverse of :func:`kappas_from_links`).

    The kappas fix S2zz, S3zz, S2xx, S3xx, m2 and m3 once the centres of
    mass lc2, lc3 are chosen; link 1's yaw inertia I1 takes up what is left
    of kappa5.

    Args:
        params: the kappas and geometry (default: the paper's).
        choices: the free choices (default: :class:`RealisationChoices`).

    Returns:
        (link1, link2, link3).

    Raises:
        InfeasibleError: the kappas and choices admit no physical links
            (a negative mass, a negative second moment or a negative I1),
            naming the quantity.
    """
    p = params or PaperParameters()
    c = choices or RealisationChoices()
    l2 = p.a2
    m3 = p.kappa2 / c.lc3
    m2 = (p.kappa1 - m3 * l2) / c.lc2
    if m2 <= 0.0:
        raise InfeasibleError("kappa1", p.kappa1, f"leaves link 2 mass {m2:.6g} kg <= 0 with lc2={c.lc2}, lc3={c.lc3}")
    s3zz = 0.5 * (p.kappa7 - p.kappa4)
    s3xx = 0.5 * (p.kappa7 + p.kappa4)
    s2zz = 0.5 * (p.kappa6 - p.kappa3)
    s2xx = 0.5 * (p.kappa6 + p.kappa3) - m3 * l2**2
    for name, value, source in (
        ("S3zz", s3zz, "kappa7 - kappa4"),
        ("S2zz", s2zz, "kappa6 - kappa3"),
    ):
        if value < 0.0:
            raise InfeasibleError(name, value, f"a second moment must be >= 0 (it is ({source})/2)")
    s3xx_c = s3xx - m3 * c.lc3**2
    s2xx_c = s2xx - m2 * c.lc2**2
    for name, value in (("S3xx_c", s3xx_c), ("S2xx_c", s2xx_c)):
        if value < 0.0:
            raise InfeasibleError(name, value, "central second moment along the link must be >= 0; choose another lc")
    I1 = p.kappa5 - (
        (m2 + m3) * p.ae**2 + 0.5 * (s2xx + s2zz) + c.sigma_yy2 + 0.5 * m3 * l2**2 + 0.5 * (s3xx + s3zz) + c.sigma_yy3
    )
    if I1 < 0.0:
        raise InfeasibleError("kappa5", p.kappa5, f"leaves the base body a yaw inertia I1={I1:.6g} kg m^2 < 0")
    link1 = LinkInertial("body", c.m1, np.array([0.0, 0.0, c.c1z]), np.diag([I1, I1, I1]))
    link2 = LinkInertial(
        "upper_arm", m2, np.array([c.lc2, 0.0, 0.0]), _inertia_from_central_moments(s2xx_c, c.sigma_yy2, s2zz)
    )
    link3 = LinkInertial(
        "forearm", m3, np.array([c.lc3, 0.0, 0.0]), _inertia_from_central_moments(s3xx_c, c.sigma_yy3, s3zz)
    )
    return link1, link2, link3
