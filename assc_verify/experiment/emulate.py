"""One emulated experiment of Sec. 3.2: warm start, the digital loop on the motor-driven plant, its figures."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify._check import require_type
from assc_verify.control.laws import Controller, make_controller
from assc_verify.errors import ResourceError
from assc_verify.experiment.hardware import DigitalLoop, Effects, ExperimentSetup, Hardware
from assc_verify.experiment.loop import experiment_engine, experiment_scenario
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.result import SimulationResult

Array = NDArray[np.float64]
MAX_PERIODS = 2_000_000
"""Control periods one run may take (a few hundred MB of log)."""

_WARM: dict[tuple[Any, ...], Array] = {}


def warm_start_weights(controller: Controller, seed: int = 0, *, robot: Robot) -> Array:
    """The weights at the end of the paper's simulation (Sec. 3.1 scenario, this disturbance seed, fast engine)
    on ``robot``.

    This is how the library reads "we use the convergence weights in the simulation for the
    experiment": the run is the simulation the paper shows, its last weights the experiment's first.
    A controller without weights returns an empty array.
    """
    if not controller.adaptive:
        return np.zeros(0)
    key = (repr(controller), seed, None if robot is None else _robot_key(robot))
    if key not in _WARM:
        from assc_verify.simulation.run import simulate
        from assc_verify.simulation.scenario import Scenario

        run = simulate(controller, Scenario(seed=seed), robot=robot)
        if run.result.diverged:  # pragma: no cover - the paper's scenario does not diverge with these laws
            raise ResourceError("warm_start", "sim", "the simulation that supplies the weights diverged")
        _WARM[key] = np.array(run.result.W[-1])
    return _WARM[key].copy()


def _robot_key(robot: Robot) -> tuple[Any, ...]:
    """What a warm start depends on of a robot: its name, its model's structure and nominal parameters."""
    return (robot.name, robot.source, robot.dynamics.structure, np.asarray(robot.dynamics.nominal).tobytes())


@dataclass(frozen=True)
class Experiment:
    """An emulated experiment and its numbers.

    Attributes:
        run: the logged run (a :class:`~assc_verify.simulation.SimulationResult`, engine ``"experiment"``;
            the hardware's channels are among its signals).
        setup: what ran (duration, warm start, seed); hardware, loop, effects: the rig, the digital loop
            and the effects switched on; robot: the robot on the rig.
        max_error_after_convergence: per joint max |phi_d - phi| from ``setup.convergence_time`` on
            [rad], or None when the run ends before it (or diverged before it).
        rms_error: per joint RMS of the error over the whole run [rad].
        peak_duty: per joint largest |duty| applied.
        saturated_fraction: per joint share of control instants whose duty had to be clipped.
    """

    run: SimulationResult
    setup: ExperimentSetup
    hardware: Hardware
    loop: DigitalLoop
    effects: Effects
    robot: Robot
    max_error_after_convergence: list[float] | None
    rms_error: list[float]
    rms_error_before_convergence: list[float]
    peak_duty: list[float]
    saturated_fraction: list[float]
    wall_time_s: float

    def summary(self) -> dict[str, Any]:
        """The figures of ``assc-verify experiment --json``."""
        r, hw, lp = self.run, self.hardware, self.loop
        return {
            "controller": r.controller,
            "period_s": lp.period,
            "duration_s": self.setup.duration,
            "convergence_time_s": self.setup.convergence_time,
            "diverged": r.diverged,
            "diverged_at_s": r.diverged_at,
            "max_error_after_convergence": self.max_error_after_convergence,
            "rms_error": self.rms_error,
            "rms_error_before_convergence": self.rms_error_before_convergence,
            "peak_duty": self.peak_duty,
            "saturated_fraction": self.saturated_fraction,
            "quantisation_step_rad": hw.joint_resolution if self.effects.encoder else 0.0,
            "warm_start": self.setup.warm_start,
            "seed": self.setup.seed,
            "delay": lp.delay,
            "torque_map": lp.torque_map,
            "velocity_filter_hz": lp.velocity_filter_hz,
            "counts_per_motor_rev": hw.encoder_counts,
            "supply_v": hw.supply_voltage,
            "effects_off": [k for k, v in vars(self.effects).items() if k != "ideal" and not v],
            "wall_time_s": self.wall_time_s,
            "compile_time_s": r.compile_time_s,
        }


def norm_stats(r: Any, convergence_time: float) -> dict[str, float]:
    """RMS of ||e|| over a run, its max after ``convergence_time`` (inf if it diverged) and its RMS before."""
    en = np.linalg.norm(r.e, axis=1)
    after = r.t >= convergence_time - 1e-9
    before = ~after
    return {
        "rms": float(np.sqrt(np.mean(en**2))),
        "max_after": float(en[after].max()) if after.any() and not r.diverged else float("inf"),
        "rms_before": float(np.sqrt(np.mean(en[before] ** 2))) if before.any() else float("nan"),
    }


def measure_run(run: SimulationResult, setup: ExperimentSetup, effects: Effects) -> dict[str, Any]:
    """The numbers of an emulated run that the experiment's summary and claims read, per joint: the largest
    error after the convergence time [rad] (None if the run does not reach it), the RMS error before it and
    overall [rad], the peak duty and the share of periods with a saturated duty."""
    e = np.abs(run.e)
    after = run.t >= setup.convergence_time - 1e-9
    before = ~after
    reached = (not run.diverged) and run.t[-1] >= setup.convergence_time - 1e-9 and after.any()
    raw = np.abs(run.signals["duty_raw"])
    return {
        "max_error_after_convergence": [float(x) for x in e[after].max(axis=0)] if reached else None,
        "rms_error": [float(x) for x in np.sqrt(np.mean(e**2, axis=0))],
        "rms_error_before_convergence": [float(x) for x in np.sqrt(np.mean(e[before] ** 2, axis=0))]
        if before.any()
        else [float("nan")] * e.shape[1],
        "peak_duty": [float(x) for x in np.abs(run.signals["duty"]).max(axis=0)],
        "saturated_fraction": [float(x) for x in (raw > 1.0).mean(axis=0)]
        if effects.saturation and not effects.ideal
        else [0.0] * e.shape[1],
    }


def run_experiment(
    controller: str | Controller = "assc",
    *,
    setup: ExperimentSetup | None = None,
    hardware: Hardware | None = None,
    loop: DigitalLoop | None = None,
    effects: Effects | None = None,
    robot: Robot,
) -> Experiment:
    """Emulate the experiment for one controller (defaults: the paper's as this library reads it).

    Args:
        controller: a controller name or a :class:`~assc_verify.control.Controller` (its gains are used).
        setup: duration, convergence time, warm start (``"sim"`` or ``"zero"``), seed, initial angles.
        hardware: motor, gearbox, bridge and encoder numbers.
        loop: the digital loop (period, delay, velocity filter, torque map, RK4 steps per period).
        effects: actuator effects switched on or off.
        robot: the robot on the rig: its dynamics model is the plant's rigid body and the
            laws' nominal model, its task the path; one motor of ``hardware`` drives each of its joints.

    Raises:
        OptionError / ResourceError: bad options, or a run of more than :data:`MAX_PERIODS` periods.
    """
    require_type("controller", controller, (str, Controller), "a controller name (str) or a Controller")
    ctrl = make_controller(controller) if isinstance(controller, str) else controller
    setup = ExperimentSetup() if setup is None else setup
    hardware = Hardware() if hardware is None else hardware
    loop = DigitalLoop() if loop is None else loop
    effects = Effects() if effects is None else effects
    require_type("setup", setup, ExperimentSetup)
    require_type("hardware", hardware, Hardware)
    require_type("loop", loop, DigitalLoop)
    require_type("effects", effects, Effects)
    if robot is not None:
        require_type("robot", robot, Robot)
    n = setup.duration / loop.period
    if n > MAX_PERIODS:
        raise ResourceError(
            "duration",
            setup.duration,
            f"needs {n:.3g} control periods of {loop.period:g} s; at most {MAX_PERIODS:,} (shorten the run)",
        )
    rig = require_robot(robot)
    t0 = time.perf_counter()
    W0 = warm_start_weights(ctrl, setup.seed, robot=rig) if setup.warm_start == "sim" else None
    scenario = experiment_scenario(
        setup.duration, loop, phi0=setup.phi0, convergence_time=setup.convergence_time, seed=setup.seed
    )
    run = experiment_engine(ctrl, loop.substeps, rig).run(
        ctrl, scenario, hardware=hardware, loop=loop, effects=effects, W0=W0, robot=rig
    )
    m = measure_run(run, setup, effects)
    return Experiment(
        run=run,
        setup=setup,
        hardware=hardware,
        loop=loop,
        effects=effects,
        robot=rig,
        wall_time_s=time.perf_counter() - t0,
        **m,
    )
