"""Property 1's constants as a result: m_min, m_max, c_C, b_C and b_G, where each is attained, and how found.

    m_min <= ||M(phi)|| <= m_max,   ||C(phi, dphi)|| <= c_C ||dphi||,   ||C|| <= b_C,   ||G(phi)|| <= b_G

Norms are spectral (induced 2-norms); m_min and m_max are the extreme eigenvalues of M.  How the extremes are
found depends on the model: eq. (18) has a grid refined by IPOPT
(:func:`assc_verify.robots.scorbot.bounds.property1_bounds`); any closed form has the extremes over a
cross-check's samples (:func:`sampled_property1`), which bound the true ones from inside.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Extremum:
    """An extremum and where it is attained.

    Attributes:
        value: the bound.
        phi: the model's angles where attained, (n,) [rad] (for eq. (18) phi1 is immaterial and set to 0).
        dphi: the model's rates where attained, (n,) [rad/s], or None.
        refined: whether a local solver (IPOPT, for eq. (18)) improved on the grid or the samples.
    """

    value: float
    phi: list[float]
    dphi: list[float] | None
    refined: bool


@dataclass(frozen=True)
class Property1Result:
    """Property 1's constants over a joint box (see the module docstring).

    Attributes:
        m_min: smallest eigenvalue of M [kg m^2].
        m_max: largest eigenvalue of M [kg m^2].
        c_C: largest ||C|| per unit ||dphi|| [kg m^2].
        b_C: largest ||C|| over the velocity box [kg m^2/s].
        b_G: largest ||G|| [N m].
        velocity_box: the rate limits |dq_i| <= v_i used for b_C [rad/s].
        homogeneity_error: max |C(phi, 2 dphi) - 2 C(phi, dphi)| on the grid or the samples,
            the evidence that C is linear in dphi (so unbounded in it).
        grid: grid points per axis (0: extremes over samples).
    """

    m_min: Extremum
    m_max: Extremum
    c_C: Extremum
    b_C: Extremum
    b_G: Extremum
    velocity_box: list[float]
    homogeneity_error: float
    grid: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def sampled_property1(M: Array, C: Array, G: Array, dphi: Array, C2: Array, vlim: Array, phi: Array) -> Property1Result:
    """Property 1's constants as extremes over the samples (``grid`` = 0 marks them as sampled)."""
    eig = np.linalg.eigvalsh(M)
    normC = np.linalg.norm(C, ord=2, axis=(1, 2))
    speed = np.linalg.norm(dphi, axis=1)
    cC = np.where(speed > 0, normC / np.where(speed > 0, speed, 1.0), 0.0)
    normG = np.linalg.norm(G, axis=1)

    def ext(values: NDArray[np.floating[Any]], arg: int, with_rate: bool) -> Extremum:
        return Extremum(float(values[arg]), phi[arg].tolist(), dphi[arg].tolist() if with_rate else None, False)

    return Property1Result(
        m_min=ext(eig[:, 0], int(np.argmin(eig[:, 0])), False),
        m_max=ext(eig[:, -1], int(np.argmax(eig[:, -1])), False),
        c_C=ext(cC, int(np.argmax(cC)), True),
        b_C=ext(normC, int(np.argmax(normC)), True),
        b_G=ext(normG, int(np.argmax(normG)), False),
        velocity_box=vlim.tolist(),
        homogeneity_error=float(np.abs(C2 - 2 * C).max()),
        grid=0,
    )


def spectral_norm(A: Array) -> Array:
    """Largest singular value of each matrix in a stack (N, n, n), via eig(A^T A)."""
    AtA = np.einsum("nki,nkj->nij", A, A)
    return np.sqrt(np.maximum(np.linalg.eigvalsh(AtA)[:, -1], 0.0))
