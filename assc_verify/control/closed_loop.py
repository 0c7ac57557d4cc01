"""The closed loop, built once: a law on a robot's dynamics model, and the plant's answer to its torque.

Every closed loop the library evaluates symbolically or in NumPy is built here:

* the compiled engine's RK4 step (:func:`assc_verify.simulation.compiled_engine.step_functions`), with the
  plant's parameters switched at the load change, the disturbance and the torque limit;
* the Lyapunov function's exact derivative along ASSC's loop (:class:`assc_verify.stability.lyapunov.ClosedLoop`),
  with the disturbance as an input and the switching gain replaced where the proof's constant one is meant;
* a user's candidate's exact derivative and its NumPy central differences
  (:mod:`assc_verify.stability.candidate.search`), without disturbance;
* the linearised sampled-data map's plant (:mod:`assc_verify.stability.sampled`) and the emulated rig's, whose
  motors add the reflected rotor inertia (:mod:`assc_verify.experiment.loop`), through :func:`acceleration`.

The plant is the model's equation of motion, M(phi) ddphi = tau - tau_d - C(phi, dphi) dphi - G(phi) - F(dphi),
solved for ddphi.  The independent second computation is the reference engine
(:mod:`assc_verify.simulation.reference`: Pinocchio's ABA and the law in NumPy), which deliberately does not use
this module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from assc_verify.control.laws import Controller, LawOutput


class Loop(NamedTuple):
    """The closed loop at one state (CasADi expressions or NumPy values, as the backend's).

    Attributes:
        law: the law's output (its command before the limit, its weight rate, its signals).
        command: the torque applied [N m], (n,): the law's, or what ``command`` made of it, saturated at the limit.
        terms: the plant's (M, C, G, F) at the state.
        ddphi: the joints' acceleration [rad/s^2], (n,).
        rate: d/dt of the loop's state (phi, dphi, W_hat): (dphi, ddphi, dW_hat/dt), (2 n + weights,).
    """

    law: LawOutput
    command: Any
    terms: tuple[Any, Any, Any, Any]
    ddphi: Any
    rate: Any


def acceleration(
    ops: Any, terms: tuple[Any, Any, Any, Any], dphi: Any, torque: Any, disturbance: Any = None, inertia: Any = None
) -> Any:
    """ddphi of M ddphi = torque - disturbance - C dphi - G - F (``inertia`` added to M where given: a motor's
    reflected rotor inertia), on the backend ``ops`` (:data:`~assc_verify.control.ops.CASADI` or
    :data:`~assc_verify.control.ops.NUMPY`)."""
    M, C, G, F = terms
    force = torque if disturbance is None else torque - disturbance
    return ops.solve(M if inertia is None else M + inertia, force - ops.mv(C, dphi) - G - F)


def closed_loop(
    controller: Controller,
    ops: Any,
    gains: Any,
    phi: Any,
    dphi: Any,
    reference: tuple[Any, Any, Any],
    weights: Any,
    theta: Any,
    *,
    plant: Any = None,
    disturbance: Any = None,
    limit: Any = None,
    command: Callable[[LawOutput], Any] | None = None,
) -> Loop:
    """The law closed on the plant at one state.

    Args:
        controller: the law.
        ops: a backend bound to the robot's dynamics model (``ops.with_model(robot.dynamics)``): the law's nominal
            model and the plant's.
        gains: the law's gains as the backend's values (``controller.gain_values(...)``).
        phi: the joints' angles [rad], (n,).
        dphi: the joints' rates [rad/s], (n,).
        reference: (phi_d, dphi_d, ddphi_d) at the state's time.
        weights: the adaptive weights W_hat (flattened column-major; empty for a fixed law).
        theta: the nominal parameter vector, the law's model.
        plant: the plant's parameter vector (default ``theta``: the plant is the nominal model).
        disturbance: tau_d [N m], (n,), or None for none.
        limit: the torque limit [N m] (each joint's command clipped to [-limit, limit]), or None.
        command: what the law's output becomes as the applied torque (default its ``command``).
    """
    out = controller.law(ops, gains, phi, dphi, reference, weights, theta)
    tau = out.command if command is None else command(out)
    if limit is not None:
        tau = ops.clip(tau, -limit, limit)
    terms = tuple(ops.model(phi, dphi, theta if plant is None else plant))
    ddphi = acceleration(ops, terms, dphi, tau, disturbance)  # type: ignore[arg-type]
    nw = controller.weight_count(ops.dynamics.n)
    rate = ops.cat([dphi, ddphi, ops.flat(out.weight_rate)[:nw]]) if nw else ops.cat([dphi, ddphi])
    return Loop(out, tau, terms, ddphi, rate)  # type: ignore[arg-type]
