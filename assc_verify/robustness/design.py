"""The sweep's design: a seeded space-filling set of points (scipy.stats.qmc: scrambled Sobol or Latin
hypercube) over the plausible ranges of some assumptions."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from assc_verify._check import integer
from assc_verify.claims.assumptions import Assumption
from assc_verify.errors import OptionError

METHODS = ("sobol", "lhs")
MAX_SAMPLES = 100_000


@dataclass(frozen=True)
class Design:
    """A space-filling design over some assumptions.

    Attributes:
        method: ``"sobol"`` (scrambled) or ``"lhs"``.
        samples: number of points.
        seed: the design's seed.
        assumptions: the varied assumptions, in column order.
        unit: positions in [0, 1]^d, shape (samples, d).
    """

    method: str
    samples: int
    seed: int
    assumptions: tuple[Assumption, ...]
    unit: np.ndarray

    @property
    def values(self) -> np.ndarray:
        """The assumptions' values at each point, shape (samples, d), in their units."""
        cols = [a.value_at(self.unit[:, j]) for j, a in enumerate(self.assumptions)]
        return np.column_stack(cols) if cols else np.zeros((self.samples, 0))

    def point(self, i: int) -> dict[str, float]:
        return self.points()[i]

    def points(self) -> list[dict[str, float]]:
        """Every point as name -> value (the values computed once for all of them)."""
        names = [a.name for a in self.assumptions]
        return [dict(zip(names, map(float, row), strict=True)) for row in self.values]


def make_design(assumptions: Sequence[Assumption], samples: int, seed: int = 0, method: str = "sobol") -> Design:
    """A seeded design of ``samples`` points over the assumptions' ranges."""
    from scipy.stats import qmc

    samples = integer("samples", samples, 2, MAX_SAMPLES)
    seed = integer("seed", seed, 0)
    if method not in METHODS:
        raise OptionError("method", method, f"must be one of {', '.join(METHODS)}")
    d = len(assumptions)
    if d == 0:
        raise OptionError("claims", "", "the selected claims depend on no assumption to sweep")
    if method == "sobol":
        with warnings.catch_warnings():  # balance needs a power of 2; any count is still space-filling
            warnings.simplefilter("ignore", UserWarning)
            unit = qmc.Sobol(d, scramble=True, seed=seed).random(samples)
    else:
        unit = qmc.LatinHypercube(d, seed=seed).random(samples)
    return Design(method, samples, seed, tuple(assumptions), unit)
