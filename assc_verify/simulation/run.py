"""Running scenarios: one run, the engine cross-check, the step-size study, and seeded batches."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from assc_verify._check import integer, require_type
from assc_verify._memo import KeptValues
from assc_verify.control.laws import Controller, make_controller
from assc_verify.errors import OptionError
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.engines import RunPlan
from assc_verify.simulation.metrics import Metrics, compute_metrics
from assc_verify.simulation.result import SimulationResult
from assc_verify.simulation.scenario import Scenario

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Run:
    """A run and its metrics (metrics of the logged part if it diverged)."""

    result: SimulationResult
    metrics: Metrics
    surface_gain: float | None = None
    """Lambda_2 of the law's sliding surface [1/s] (the run's own gain), None for a law without one."""
    robot: Robot | None = None
    """The robot the run ran on (:func:`execute` sets it)."""

    def approximation_error(self) -> Any:
        """||psi - psi_hat|| along the log [N m] (:func:`~assc_verify.simulation.metrics.approximation_error`), or
        None for a law without a network estimate or a sliding surface."""
        from assc_verify.simulation.metrics import approximation_error

        if self.surface_gain is None or self.robot is None:
            return None
        return approximation_error(self.result, L2=self.surface_gain, robot=self.robot)

    def summary(self) -> dict[str, Any]:
        """The figures of ``assc-verify simulate --json``."""
        r, m = self.result, self.metrics
        return {
            "controller": r.controller,
            "engine": r.engine,
            "robot": {"name": r.robot[0], "digest": r.robot[1]},
            "duration_s": r.scenario.duration,
            "step_s": r.scenario.step,
            "log_interval_s": r.scenario.log_interval,
            "disturbance": r.scenario.disturbance,
            "seed": r.scenario.seed,
            "load_change": [r.scenario.load_time, r.scenario.load_factor],
            "control_period_s": r.scenario.control_period,
            "wall_time_s": r.wall_time_s,
            "compile_time_s": r.compile_time_s,
            "real_time_factor": r.real_time_factor,
            "diverged": r.diverged,
            "diverged_at_s": r.diverged_at,
            "rms_error": m.rms_error,
            "max_error_after_convergence": m.max_error_after_convergence,
            "max_sync_error_after_convergence": m.max_sync_error_after_convergence,
            "chattering_tv": m.chattering_tv,
            "hf": m.chattering_hf_energy,
            "peak_torque": m.peak_torque,
            "final_weight_norm": m.final_weight_norm,
            "load_peak_before": m.load_peak_before,
            "load_peak_after": m.load_peak_after,
            "unavailable": m.unavailable,
            "metrics": m.to_dict(),
        }


def _controller(c: str | Controller) -> Controller:
    require_type("controller", c, (str, Controller), "a controller name (str) or a Controller")
    return make_controller(c) if isinstance(c, str) else c


def _scenario(sc: Scenario | None) -> Scenario:
    if sc is None:
        return Scenario()
    require_type("scenario", sc, Scenario, "a Scenario (or None for the paper's)")
    return sc


RUN_CACHE_SIZE = 32
"""Runs :func:`simulate` keeps per process (about 2.5 MB each for the paper's 50 s scenario)."""

_RUNS = KeptValues(RUN_CACHE_SIZE)
_RUN_STATS = {"runs": 0, "reused": 0}


def run_cache_stats() -> dict[str, int]:
    """Runs :func:`simulate` computed in this process and runs it handed back from its cache."""
    return dict(_RUN_STATS)


def plan(
    controller: str | Controller,
    scenario: Scenario | None = None,
    *,
    engine: str | None = None,
    robot: Robot,
    path: Any = None,
) -> RunPlan:
    """Resolve a run's inputs once, here: the law, the scenario, the robot, the engine and the path.

    Args:
        controller: a name of :data:`assc_verify.control.CONTROLLERS` or a controller.
        scenario: default the paper's.
        engine: a name of :data:`assc_verify.simulation.engines.ENGINES` (default ``"fast"``, the compiled
            engine; sampled-data control and quantisation run on the reference engine,
            :func:`~assc_verify.simulation.engines.engine_for`, and so does a law that cannot be built on CasADi
            symbols, :func:`~assc_verify.control.user.casadi_problem`, which the compiled engine refuses).
        robot: the :class:`~assc_verify.robot.Robot` to run on (a name or a URDF path is resolved at the edge,
            :func:`assc_verify.plugins.resolve`).
        path: a periodic workspace path (default the robot's own,
            :func:`~assc_verify.kinematics.references.default_path`).

    Raises:
        OptionError: unknown engine; ArgumentTypeError: an input of the wrong type (a robot that is not a Robot).
    """
    from assc_verify.simulation.engines import engine_for

    robot = require_robot(robot)
    if path is not None and not (callable(getattr(path, "evaluate", None)) and hasattr(path, "period")):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("path", path, "a periodic workspace path (CirclePath) or None for the robot's own")
    sc = _scenario(scenario)
    if robot.task is not None and len(sc.phi0) != robot.n:  # a robot with a task starts at the scenario's phi0
        raise OptionError("phi0", sc.phi0, f"must be {robot.n} angles for {robot.name}, one per joint")
    law = _controller(controller)
    eng = engine_for(engine, sc)
    if eng.name == "fast":
        from assc_verify.control.user import casadi_problem
        from assc_verify.simulation.engines import get_engine

        why = casadi_problem(law, robot)
        if why is not None and engine is not None:
            raise OptionError(
                "engine", engine, f"compiles the law with CasADi, and {law.name} is NumPy-only ({why}); use reference"
            )
        if why is not None:
            eng = get_engine("reference")
    return RunPlan(law, sc, robot, eng, path)


def simulate(
    controller: str | Controller,
    scenario: Scenario | None = None,
    *,
    engine: str | None = None,
    progress: Progress | None = None,
    robot: Robot,
    path: Any = None,
) -> Run:
    """Simulate one scenario and compute its metrics.  A divergent run is returned with ``diverged`` set.

    The inputs are those of :func:`plan`; ``progress`` receives progress lines (reference engine).

    Raises:
        OptionError: unknown engine; EngineSupportError: an engine that cannot run the robot.
    """
    return execute(plan(controller, scenario, engine=engine, robot=robot, path=path), progress)


def execute(p: RunPlan, progress: Progress | None = None) -> Run:
    """Run a plan and measure it (:func:`~assc_verify.simulation.metrics.compute_metrics` with the law's own
    sliding-surface gain); a run already computed for the same plan in this process is handed back."""
    ctrl, sc, robot = p.controller, p.scenario, p.robot
    # a run is a value: the same engine, law (its gains), scenario and robot give the same object
    # (exact: the reprs of floats round-trip; a NumPy array's repr rounds, so a law or scenario holding
    # one is not cached)
    key = None if p.path is not None else (p.engine.name, type(ctrl), repr(ctrl), repr(sc), id(robot))
    if key is not None and ("array(" in key[2] or "array(" in key[3]):
        key = None
    kept = None if key is None else _RUNS.get(key)
    if kept is not None:
        _RUN_STATS["reused"] += 1
        return kept
    res = p.run(progress)
    run = Run(res, compute_metrics(res, L2=ctrl.surface_gain, robot=robot), ctrl.surface_gain, robot)
    _RUN_STATS["runs"] += 1
    if key is not None:
        _RUNS.put(key, run, keep=robot)
    return run


@dataclass(frozen=True)
class EngineComparison:
    """Fast against reference engine on the same scenario.

    Attributes:
        controller: name.
        max_state_difference: largest |phi_fast - phi_ref| over the run [rad].
        metric_differences: relative difference of each headline metric.
        wall_fast, wall_reference: [s]; rtf_* real-time factors.
    """

    controller: str
    duration: float
    max_state_difference: float
    max_rate_difference: float
    metric_differences: dict[str, float]
    wall_fast: float
    wall_reference: float
    rtf_fast: float
    rtf_reference: float


HEADLINE = ("rms_error", "max_error_after_convergence", "max_sync_error_after_convergence", "peak_torque")


def compare_engines(
    controller: str | Controller, scenario: Scenario, progress: Progress | None = None, *, robot: Robot
) -> EngineComparison:
    """Run both engines on one scenario on ``robot`` and measure how far apart they are."""
    ctrl = _controller(controller)
    require_type("scenario", scenario, Scenario)
    fast = simulate(ctrl, scenario, engine="fast", robot=robot)
    ref = simulate(ctrl, scenario, engine="reference", progress=progress, robot=robot)
    n = min(fast.result.t.size, ref.result.t.size)
    diffs = {}
    for k in HEADLINE:
        a, b = getattr(fast.metrics, k), getattr(ref.metrics, k)
        if a is not None and b is not None:  # after-convergence metrics of a short run are not available
            diffs[k] = abs(a - b) / max(abs(b), 1e-300)
    return EngineComparison(
        controller=ctrl.name,
        duration=scenario.duration,
        max_state_difference=float(np.abs(fast.result.phi[:n] - ref.result.phi[:n]).max()),
        max_rate_difference=float(np.abs(fast.result.dphi[:n] - ref.result.dphi[:n]).max()),
        metric_differences=diffs,
        wall_fast=fast.result.wall_time_s,
        wall_reference=ref.result.wall_time_s,
        rtf_fast=fast.result.real_time_factor,
        rtf_reference=ref.result.real_time_factor,
    )


@dataclass(frozen=True)
class StepStudy:
    """Metrics at step h and h/2 and their relative differences."""

    controller: str
    step: float
    metrics_h: dict[str, float]
    metrics_h2: dict[str, float]
    relative_difference: dict[str, float]

    @property
    def worst(self) -> float:
        """The largest relative difference of the study, over its quantities."""
        return max(self.relative_difference.values())


def step_study(
    controller: str | Controller, scenario: Scenario | None = None, *, engine: str = "fast", robot: Robot
) -> StepStudy:
    """Headline metrics at the scenario's step and at half of it on ``robot`` (fast engine by default)."""
    sc = _scenario(scenario)
    a = simulate(controller, sc, engine=engine, robot=robot)
    b = simulate(controller, dataclasses.replace(sc, step=sc.step / 2), engine=engine, robot=robot)
    ma = {k: getattr(a.metrics, k) for k in HEADLINE if getattr(a.metrics, k) is not None}
    mb = {k: getattr(b.metrics, k) for k in ma}
    rel = {k: abs(ma[k] - mb[k]) / max(abs(mb[k]), 1e-300) for k in HEADLINE}
    return StepStudy(a.result.controller, sc.step, ma, mb, rel)


_WORKER_ROBOTS: dict[str, Robot] = {}
"""The robots a worker process received, by model digest: every task of a batch brings its own unpickled copy,
and the per-robot caches (the joint reference's tables, the runs) key on the robot, so the first copy serves them
all."""


def _batch_worker(args: tuple[str | Controller, Scenario, Robot]) -> dict[str, Any]:
    controller, sc, robot = args
    robot = _WORKER_ROBOTS.setdefault(robot.digest, robot)
    run = simulate(controller, sc, engine="fast", robot=robot)
    s = run.summary()
    s.pop("metrics")
    return s


def batch(
    controller: str | Controller,
    scenario: Scenario | None = None,
    seeds: Sequence[int] = range(100),
    workers: int | None = None,
    *,
    robot: Robot,
) -> tuple[list[dict[str, Any]], float]:
    """Seeded disturbance runs on the fast engine, on Dask worker processes (a local cluster for the call).

    Args:
        controller: a name or a controller (its gains are used).
        scenario: default the paper's; each run replaces its seed.
        seeds: the disturbance seeds.
        workers: worker processes (1: in this process; default both cores).
        robot: the robot (pickled to the workers).

    Returns:
        (one summary per seed, wall time [s]).
    """
    sc = _scenario(scenario)
    plan(controller, sc, engine="fast", robot=robot)  # every input checked before a worker starts
    seeds = [integer("seeds[]", s, 0) for s in seeds]
    if workers is not None:
        integer("workers", workers, 1, 1024)
    jobs = [(controller, dataclasses.replace(sc, seed=s), robot) for s in seeds]
    n = workers or min(2, os.cpu_count() or 1)
    if n > 1:  # compile once, before the workers load it from the disk cache
        simulate(controller, dataclasses.replace(sc, duration=sc.log_interval * 2), robot=robot)
    t0 = time.perf_counter()
    if n <= 1 or len(jobs) <= 1:
        out = [_batch_worker(j) for j in jobs]
    else:  # the same machinery as the robustness sweep: Dask, one single-threaded worker process per core
        from assc_verify.cluster import dask_client

        with dask_client(n) as (client, _where):
            t0 = time.perf_counter()
            futures = client.map(_batch_worker, jobs, pure=False, retries=2)
            out = client.gather(futures)
    return out, time.perf_counter() - t0
