"""The few operations the control laws need, for two backends.

Each control law in :mod:`assc_verify.control.laws` is written once against
this interface; :data:`NUMPY` evaluates it on arrays (the reference engine,
the tests), :data:`CASADI` builds symbolic expressions that the compiled engine
compiles.  Vectors are (n,) arrays for NumPy and (n, 1) SX for CasADi;
``reshape`` is column-major in both.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from assc_verify.control.fuzzy import FuzzyGain
from assc_verify.errors import OptionError


@functools.lru_cache(maxsize=64)
def _const(values: tuple[float, ...]) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    arr.setflags(write=False)  # shared between calls
    return arr


class NumpyOps:
    """Backend on NumPy arrays.

    :meth:`with_model` gives a backend whose ``model`` is a :class:`~assc_verify.dynamics.DynamicsModel` (a
    robot's), for the laws that use the nominal model; this one has none.
    """

    name = "numpy"
    dynamics: Any = None
    exp = staticmethod(np.exp)
    sign = staticmethod(np.sign)

    # The reference engine calls these some 10^5 times per simulated second, so each takes the shortest
    # NumPy route to the same numbers (no generic wrappers; the values are those of the generic calls).
    @staticmethod
    def cat(parts: Sequence[Any]) -> Any:
        if all(isinstance(p, np.ndarray) and p.ndim == 1 for p in parts):
            return np.concatenate(parts)
        if all(isinstance(p, (float, np.floating)) for p in parts):
            return np.array(parts, dtype=float)
        return np.hstack(parts).astype(float)

    @staticmethod
    def roll(x: Any) -> Any:
        """(x2, ..., xn, x1)."""
        return np.concatenate((x[1:], x[:1]))

    @staticmethod
    def const(values: Sequence[float]) -> Any:
        if isinstance(values, tuple):
            return _const(values)
        return np.asarray(values, dtype=float)

    @staticmethod
    def total(x: Any) -> Any:
        return float(np.asarray(x).sum())

    @staticmethod
    def dot(a: Any, b: Any) -> Any:
        return float(np.dot(a, b))

    @staticmethod
    def mv(A: Any, x: Any) -> Any:
        return A @ x

    @staticmethod
    def mtv(A: Any, x: Any) -> Any:
        return A.T @ x

    @staticmethod
    def outer(a: Any, b: Any) -> Any:
        return np.outer(a, b)

    @staticmethod
    def reshape(x: Any, shape: tuple[int, int]) -> Any:
        return np.reshape(x, shape, order="F")

    @staticmethod
    def flat(A: Any) -> Any:
        return np.reshape(A, -1, order="F")

    @staticmethod
    def sqrt(x: Any) -> Any:
        return np.sqrt(x)

    @staticmethod
    def clip(x: Any, lo: float, hi: float) -> Any:
        return x.clip(lo, hi) if isinstance(x, np.ndarray) else np.clip(x, lo, hi)  # the method: no wrapper

    @staticmethod
    def solve(A: Any, b: Any) -> Any:
        """x of A x = b."""
        return np.linalg.solve(A, b)

    @staticmethod
    def fuzzy(gain: FuzzyGain, s_norm: Any, K1: Any, K2: Any) -> Any:
        """The same tabulated Mamdani output as the CasADi backend (np.interp on the table's knots).

        :meth:`FuzzyGain.beta` is the exact evaluation; the table matches it to
        the interpolation error tested in tests/test_control.py.
        """
        u, c = gain.numpy_table()
        return K2 * float(np.interp(min(max(K1 * s_norm, 0.0), 1.0), u, c))

    def with_model(self, dynamics: Any) -> NumpyOps:
        """This backend with ``model`` taken from a dynamics model (``p`` is then its parameter vector)."""
        ops = NumpyOps()
        ops.dynamics = dynamics
        return ops

    def model(self, phi: Any, dphi: Any, p: Any) -> tuple[Any, Any, Any, Any]:
        """(M, C, G, F) of the bound dynamics model at one state; ``p`` is its parameter vector.

        Raises:
            OptionError: a backend without a model (:meth:`with_model` binds one).
        """
        return tuple(_bound(self).numpy_terms(phi, dphi, p))  # type: ignore[return-value]


class CasadiOps:
    """Backend on CasADi SX; the fuzzy gain is a lookup table of the exact Mamdani output.

    :meth:`with_model` gives a backend whose ``model`` is a dynamics model's CasADi terms (the compiled
    engine's); this one has none.
    """

    name = "casadi"
    exp = staticmethod(ca.exp)
    sign = staticmethod(ca.sign)
    dynamics: Any = None

    @staticmethod
    def cat(parts: Sequence[Any]) -> Any:
        return ca.vertcat(*parts)

    @staticmethod
    def roll(x: Any) -> Any:
        """(x2, ..., xn, x1)."""
        return ca.vertcat(x[1:], x[0])

    @staticmethod
    def const(values: Sequence[float]) -> Any:
        return ca.DM(list(values))

    @staticmethod
    def total(x: Any) -> Any:
        return ca.sum1(x)

    @staticmethod
    def dot(a: Any, b: Any) -> Any:
        return ca.dot(a, b)

    @staticmethod
    def mv(A: Any, x: Any) -> Any:
        return ca.mtimes(A, x)

    @staticmethod
    def mtv(A: Any, x: Any) -> Any:
        return ca.mtimes(A.T, x)

    @staticmethod
    def outer(a: Any, b: Any) -> Any:
        return ca.mtimes(a, b.T)

    @staticmethod
    def reshape(x: Any, shape: tuple[int, int]) -> Any:
        return ca.reshape(x, shape[0], shape[1])

    @staticmethod
    def flat(A: Any) -> Any:
        return ca.vec(A)

    @staticmethod
    def sqrt(x: Any) -> Any:
        return ca.sqrt(x)

    @staticmethod
    def clip(x: Any, lo: float, hi: float) -> Any:
        return ca.fmin(ca.fmax(x, lo), hi)

    @staticmethod
    def solve(A: Any, b: Any) -> Any:
        """x of A x = b (CasADi's symbolic solve)."""
        return ca.solve(A, b)

    @staticmethod
    def fuzzy(gain: FuzzyGain, s_norm: Any, K1: Any, K2: Any) -> Any:
        return K2 * gain.casadi_table()(ca.fmin(ca.fmax(K1 * s_norm, 0.0), 1.0))

    def with_model(self, dynamics: Any) -> CasadiOps:
        """This backend with ``model`` taken from a dynamics model (``p`` is then its parameter vector)."""
        ops = CasadiOps()
        ops.dynamics = dynamics
        return ops

    def model(self, phi: Any, dphi: Any, p: Any) -> tuple[Any, Any, Any, Any]:
        """(M, C, G, F) of the bound dynamics model as expressions of SX phi, dphi and its parameter vector p.

        Raises:
            OptionError: a backend without a model (:meth:`with_model` binds one).
        """
        return tuple(_bound(self).casadi_terms(phi, dphi, p))  # type: ignore[return-value]


def _bound(ops: Any) -> Any:
    if ops.dynamics is None:
        raise OptionError(
            "ops", ops.name, "has no dynamics model for a model-based law; bind one with ops.with_model(robot.dynamics)"
        )
    return ops.dynamics


NUMPY = NumpyOps()
CASADI = CasadiOps()
