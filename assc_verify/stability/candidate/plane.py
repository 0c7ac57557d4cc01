"""dV/dt of a candidate over a plane of two joints' rates at one state, for a figure."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from assc_verify.errors import OptionError
from assc_verify.stability.candidate.search import candidate_function

if TYPE_CHECKING:
    from assc_verify.robot import Robot


def rate_plane(
    controller: Any,
    V: Callable[..., Any],
    robot: Robot,
    state: dict[str, Any],
    *,
    setpoint: Any = None,
    rate: float = 2.0,
    joints: tuple[int, int] | None = None,
    points: int = 81,
    name: str = "",
) -> dict[str, Any]:
    """dV/dt over a plane of rates at one state: the rates of two joints over [-rate, rate]^2 [rad/s], the other
    rates, the angles, the weights and t as in ``state`` (a counterexample's dict: t, phi, dphi, W).

    Args:
        joints: the two joints (0-based) whose rates vary; default the two with the largest |dphi_i| in the state
            (the first two on a tie), so that the plane holds the state's own rate as nearly as two axes can.
        points: grid points per axis (41 at most for a NumPy-only candidate, whose differences cost more).

    Returns:
        ``joints``, ``axis`` (the grid [rad/s]), ``dVdt`` (points x points, rows the first joint's rate),
        ``state``, ``derivative`` ("exact" or "central differences"), ``candidate`` and ``controller``.

    Raises:
        OptionError: joints out of range or equal, a rate or grid size out of range, a state of the wrong size.
    """
    n = robot.n
    phi, dphi = np.asarray(state["phi"], dtype=float), np.asarray(state["dphi"], dtype=float)
    W = np.asarray(state.get("W", []), dtype=float)
    if phi.shape != (n,) or dphi.shape != (n,):
        raise OptionError("state", state, f"needs {n} angles and {n} rates for {robot.name}")
    if n < 2:
        raise OptionError("robot", robot.name, "has one joint: there is no plane of rates")
    if joints is None:
        order = np.argsort(-np.abs(dphi), kind="stable")
        joints = (int(min(order[:2])), int(max(order[:2])))
    i, j = joints
    if not (0 <= i < n and 0 <= j < n and i != j):
        raise OptionError("joints", joints, f"must name two different joints of 0..{n - 1}")
    if not (np.isfinite(rate) and rate > 0):
        raise OptionError("rate", rate, "must be a finite number > 0 [rad/s]")
    fn = candidate_function(controller, V, robot, setpoint, name)
    exact = hasattr(fn, "n_in")
    if not (2 <= points <= (401 if exact else 41)):
        raise OptionError("points", points, f"must be 2 to {401 if exact else 41} per axis")
    axis = np.linspace(-rate, rate, points)
    A, B = np.meshgrid(axis, axis, indexing="ij")
    rates = np.tile(dphi, (A.size, 1))
    rates[:, i], rates[:, j] = A.ravel(), B.ravel()
    t = float(state.get("t", 0.0))
    if exact:
        m = A.size
        out = fn.map(m)(t, np.tile(phi, (m, 1)).T, rates.T, np.tile(W, (m, 1)).T)
        dV = np.asarray(out[1], dtype=float).reshape(A.shape)
    else:
        dV = np.array([fn(t, phi, r, W)[1] for r in rates], dtype=float).reshape(A.shape)
    return {
        "joints": (i, j),
        "axis": axis,
        "dVdt": dV,
        "state": {"t": t, "phi": phi.tolist(), "dphi": dphi.tolist(), "W": W.tolist()},
        "derivative": "exact" if exact else "central differences",
        "candidate": name or getattr(V, "__name__", "V"),
        "controller": controller.name,
    }
