"""One link's inertial parameters in its own frame: mass, centre of mass, inertia, and the moments built from them.

h = m c                                    (first moment)
S = tr(I_c)/2 * 1 - I_c + m c c^T          (second moments about the frame origin, S_ab = integral of a b dm)
J = [[S, h], [h^T, m]]                     (pseudo-inertia: positive semi-definite iff the link is physical)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LinkInertial:
    """Inertial parameters of one link in its own frame.

    Attributes:
        name: link name.
        mass: [kg].
        com: centre of mass, shape (3,) [m].
        inertia: inertia about the centre of mass, shape (3, 3) [kg m^2].
    """

    name: str
    mass: float
    com: Array = field(default_factory=lambda: np.zeros(3))
    inertia: Array = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        object.__setattr__(self, "com", np.asarray(self.com, dtype=float).reshape(3))
        object.__setattr__(self, "inertia", np.asarray(self.inertia, dtype=float).reshape(3, 3))

    @property
    def first_moment(self) -> Array:
        """h = m c, shape (3,) [kg m]."""
        return self.mass * self.com

    @property
    def second_moments(self) -> Array:
        """S = integral of r r^T dm about the frame origin, shape (3, 3) [kg m^2]."""
        I_c = self.inertia
        return 0.5 * np.trace(I_c) * np.eye(3) - I_c + self.mass * np.outer(self.com, self.com)

    @property
    def pseudo_inertia(self) -> Array:
        """The 4x4 pseudo-inertia [[S, h], [h^T, m]]; PSD iff the link is physical."""
        J = np.zeros((4, 4))
        J[:3, :3] = self.second_moments
        J[:3, 3] = J[3, :3] = self.first_moment
        J[3, 3] = self.mass
        return J
