"""What a closed-loop run returns, and the error raised when one diverges.

Every engine (the compiled engine, the reference engine, the emulated experiment and the experiment with an
external control step) returns a :class:`SimulationResult`, and every one of them builds it through
:func:`assemble`: the fixed channels (reference and torque) are taken by name from the engine's logged
channels, the rest become named signals, and the clock is the scenario's logging interval.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.errors import AsscError
from assc_verify.simulation.scenario import Scenario

Array = NDArray[np.float64]


class DivergenceError(AsscError, RuntimeError):
    """A run left the bounded region (non-finite state or |dphi| above the limit).

    Attributes:
        t: time of the first offending step [s].
        state: the state there (phi, dphi, W_hat flattened).
        partial: the logged part of the run before it, or None.
    """

    def __init__(self, t: float, state: Array, partial: SimulationResult | None = None) -> None:
        self.t = float(t)
        self.state = np.asarray(state, dtype=float)
        self.partial = partial
        head = ", ".join(f"{x:.3g}" for x in self.state[:6])
        super().__init__(f"the closed loop diverged at t={self.t:.6g} s (phi, dphi = {head})")


@dataclass(frozen=True)
class SimulationResult:
    """A logged run, time-major: t (N,), vectors (N, 3), weights (N, n_w).

    Attributes:
        controller, engine: names.
        scenario: the scenario that ran.
        t: log times [s].
        phi, dphi: plant state in the paper's angles [rad, rad/s].
        phid, dphid, ddphid: the reference.
        tau: control torque tau_phi [N m] (after limits, as applied).
        tau_d: disturbance [N m].
        W: adaptive weights, flattened column-major (N, n_w); n_w = 0 for fixed laws.
        signals: extra logged signals of the law (``s``, ``beta``, ``psi_hat``, ``z``, ``dz``); the emulated
            experiment adds its hardware's channels (``phi_meas``, ``dphi_meas``, ``duty``, ``duty_raw``,
            ``counts``, ``current``, ``energy``).
        diverged: the run stopped early; diverged_at is then its time [s].
        wall_time_s: integration time [s]; compile_time_s: code generation/compilation in this call [s].
        robot: the robot the run ran on, its name and the digest of its model
            (:attr:`assc_verify.robot.Robot.digest`), ``(name, digest)``; ``("", "")`` for a result built by hand.
    """

    controller: str
    engine: str
    scenario: Scenario
    t: Array
    phi: Array
    dphi: Array
    phid: Array
    dphid: Array
    ddphid: Array
    tau: Array
    tau_d: Array
    W: Array
    signals: dict[str, Array] = field(default_factory=dict)
    diverged: bool = False
    diverged_at: float | None = None
    wall_time_s: float = 0.0
    compile_time_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)
    robot: tuple[str, str] = ("", "")

    def require_robot(self, robot: Any) -> Any:
        """``robot``, checked to be the robot this run ran on (same model digest): a run's metrics, paths and
        approximation errors are read with its own robot's kinematics and model.

        Raises:
            ArgumentTypeError: ``robot`` is not a Robot.
            OptionError: another robot than the run's.
        """
        from assc_verify.errors import OptionError
        from assc_verify.robot import require_robot

        robot = require_robot(robot)
        name, digest = self.robot
        if digest and robot.digest != digest:
            raise OptionError(
                "robot", robot.name, f"is not the robot this run ran on ({name}, model digest {digest}; "
                f"{robot.name}'s is {robot.digest})"
            )  # fmt: skip
        return robot

    @property
    def e(self) -> Array:
        """Tracking error phi_d - phi (N, 3) [rad]."""
        return self.phid - self.phi

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        span = float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0
        return span / self.wall_time_s if self.wall_time_s > 0 else float("inf")


FIXED_CHANNELS = ("phid", "dphid", "ddphid", "tau")
"""The logged channels a result holds as fields, not as signals."""


def assemble(
    controller: str,
    engine: str,
    scenario: Scenario,
    *,
    phi: Array,
    dphi: Array,
    W: Array,
    tau_d: Array,
    channels: Mapping[str, Array],
    diverged_at: float | None,
    wall_time_s: float,
    compile_time_s: float = 0.0,
    signals: Iterable[str] | None = None,
    info: dict[str, Any] | None = None,
    robot: Any,
) -> SimulationResult:
    """A run's result from what its engine logged: the one place a :class:`SimulationResult` is built.

    Args:
        controller, engine: names.
        scenario: what ran; the log times are ``k * scenario.log_interval`` for the N logged rows of ``phi``.
        phi, dphi, W, tau_d: (N, n), (N, n), (N, n_w), (N, n) logged state and disturbance.
        channels: the engine's logged channels by name, N rows each; must hold :data:`FIXED_CHANNELS`.
        diverged_at: time the run left the bounded region [s], or None.
        signals: which of the other channels the result keeps as signals (default: all of them).
        info: engine-specific facts (compiled library, robot, divergent state).
        robot: the :class:`~assc_verify.robot.Robot` that ran; the result keeps its name and model digest.
    """
    n_logs = phi.shape[0]
    missing = [k for k in FIXED_CHANNELS if k not in channels]
    if missing:
        raise ValueError(f"an engine's channels lack {', '.join(missing)}")  # an engine's bug, not the user's
    keep = [k for k in channels if k not in FIXED_CHANNELS] if signals is None else list(signals)
    return SimulationResult(
        controller=controller,
        engine=engine,
        scenario=scenario,
        t=np.arange(n_logs, dtype=float) * scenario.log_interval,
        phi=phi,
        dphi=dphi,
        phid=channels["phid"][:n_logs],
        dphid=channels["dphid"][:n_logs],
        ddphid=channels["ddphid"][:n_logs],
        tau=channels["tau"][:n_logs],
        tau_d=tau_d[:n_logs],
        W=W,
        signals={k: channels[k][:n_logs] for k in keep},
        diverged=diverged_at is not None,
        diverged_at=diverged_at,
        wall_time_s=wall_time_s,
        compile_time_s=compile_time_s,
        info={} if info is None else info,
        robot=(robot.name, robot.digest),
    )
