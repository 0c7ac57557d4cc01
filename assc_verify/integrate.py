"""The one classical Runge-Kutta step every CasADi-built loop of the library uses.

Written against plain arithmetic, so it serves CasADi expressions (the
compiled engines, the sampled-data map, the experiment's plant) and NumPy
arrays alike.  The NumPy reference engine keeps its own stage loop on
(q, dq, W) because it indexes a pre-sampled reference by stage; it is the
independent side of the engine cross-check.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def rk4_step(f: Callable[..., Any], x: Any, h: Any, *args: Any, t: Any = None) -> Any:
    """x(t + h) by one RK4 step of dx/dt = f(x, *args) (or f(x, t, *args) when ``t`` is given)."""
    if t is None:
        k1 = f(x, *args)
        k2 = f(x + 0.5 * h * k1, *args)
        k3 = f(x + 0.5 * h * k2, *args)
        k4 = f(x + h * k3, *args)
    else:
        k1 = f(x, t, *args)
        k2 = f(x + 0.5 * h * k1, t + 0.5 * h, *args)
        k3 = f(x + 0.5 * h * k2, t + 0.5 * h, *args)
        k4 = f(x + h * k3, t + h, *args)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
