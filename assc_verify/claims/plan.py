"""The report's plan: its jobs, what each one measures, and the order they run in.

A job is a part of the paper (or one of the two sampled-data bisections, or the long-horizon runs, that the
stability part reads).  Its
worker measures the part with the claims layer's own functions (each part's evidence, and what the report shows
besides), then hands the measurement to the renderer the caller gives (``finish``: the report's sections), so
that the runs' arrays stay in the worker and only the rendered section travels back.  The jobs run on
:func:`assc_verify.claims.parallel.run_jobs`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from assc_verify.claims.parallel import Job

JOB_COSTS = {
    "simulation": 33.0,
    "sampled.asc": 4.0,
    "sampled.assc": 4.0,
    "stability": 20.0,
    "horizon": 7.5,
    "certified": 12.0,
    "experiment": 20.0,
    "embedded": 14.0,
    "parameters": 5.0,
    "model": 11.0,
    "trajectory": 1.5,
}
"""Rough wall time of each job on a 2-core machine with a warm cache [s] (``horizon`` and ``certified`` per
job), as ``benchmarks/bench_report.py --profile`` measured them; they only order the queue
(:func:`~assc_verify.claims.parallel.run_jobs`: the longest path to the report's end first)."""


Progress = Callable[[str], None]


# ----------------------------------------------------------------------------- the parts, on the report's robot
def _other(opts: Any, robot: Any) -> Any:
    """The robot a part's claims are asked of: None on the paper's robot (the claims then read the robot the
    assumed values describe, the paper's at its printed table), else the report's robot."""
    return None if getattr(opts, "robot", None) is None else robot


def _model(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import model

    return model.measure(robot, samples=opts.samples, seed=opts.seed, progress=say)


def _parameters(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import parameters

    return parameters.measure(robot, seed=opts.seed, workers=inner, progress=say)


def _trajectory(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import trajectory

    say("  sampling the robot's task (eq. 19 on the paper's robot) and solving its IK (CasADi)")
    return trajectory.measure(None, robot)


def _simulation(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import simulation
    from assc_verify.claims.assumptions import Inputs
    from assc_verify.control import BUILT_IN

    say(
        "  compiling (first use) and running every controller on the paper's scenario, fast engine; "
        f"{len(opts.batch_seeds)} disturbance seeds for ASSC and ASC; engine cross-check (1 s on the reference "
        "engine per controller) and step-size study"
    )
    return simulation.measure(
        Inputs(),
        _other(opts, robot),
        seed=opts.seed,
        duration=None if _other(opts, robot) is None else opts.duration,
        seeds=opts.batch_seeds,
        extras=True,
        workers=inner,
        controllers=BUILT_IN,  # not a law a user registered in this process
    )


def _stability(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    """The stability part on the report's robot: on the paper's, with the sampled-data bisections, the long
    horizon and the certified constants its own jobs computed; on another robot the same analysis without them
    (the report plans those jobs for the paper's robot only)."""
    from assc_verify.claims import stability
    from assc_verify.stability import SAMPLED_CONTROLLERS

    limits = {c: shared[f"sampled.{c}"] for c in SAMPLED_CONTROLLERS if f"sampled.{c}" in shared} or None
    if limits is not None:
        say(
            "  sampled-data limit: the bisections (compiled-engine runs, their ends rerun on the reference engine) "
            "came from their own jobs"
        )
    runs = [shared[f"horizon.{k}"] for k in opts.horizon_seeds if f"horizon.{k}" in shared]
    horizon = None
    if runs:
        from assc_verify.stability.horizon import assemble

        horizon = assemble(runs, opts.horizon_duration)
        say(f"  the weights over {horizon.duration:g} s ({len(runs)} seeds) came from their own jobs")
    slices = [shared[f"certified.{k}"] for k in range(getattr(opts, "certify_slices", 0)) if f"certified.{k}" in shared]
    if slices:
        say(f"  eps_m's branch and bound ({len(slices)} slices of t) came from their own jobs")
    return stability.evidence(
        None,
        _other(opts, robot),
        examples=opts.stability_examples,
        seed=opts.seed,
        sampled=opts.sampled_study and getattr(opts, "robot", None) is None,
        progress=say,
        limits=limits,
        horizon=horizon,
        certified_eps=slices or None,
    )


def _experiment(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import experiment

    say(
        "  emulating the experiment (ASSC and ASC warm-started, ASSC from zero weights), the loop's stability at "
        "0.01 s, each actuator effect switched off in turn, and the (period, K) map"
    )
    other = _other(opts, robot)
    return experiment.measure(
        None, other, seed=opts.seed, extras=True, duration=None if other is None else opts.duration
    )


def _embedded(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    from assc_verify.claims import embedded

    return embedded.evidence(None, _other(opts, robot), out=out / "embedded", progress=say)


def _user(opts: Any, robot: Any, shared: dict[str, Any], say: Progress, inner: int | None, out: Path) -> Any:
    """Every registered part's evidence on the report's robot at the assumed values' defaults."""
    from assc_verify.claims.assumptions import Inputs
    from assc_verify.claims.registry import user_parts

    measured = []
    for part in user_parts().values():
        say(f"  your part '{part.name}': {part.title}")
        measured.append((part, part.evidence(Inputs(), robot, seed=opts.seed)))
    return measured


MEASURES = {
    "model": _model,
    "parameters": _parameters,
    "trajectory": _trajectory,
    "simulation": _simulation,
    "stability": _stability,
    "experiment": _experiment,
    "embedded": _embedded,
    "user": _user,
}
"""Part of the paper -> what its job measures for the report, on the paper's robot or another."""


# ----------------------------------------------------------------------------- the plan
def plan(keys: Sequence[str], *, sampled: bool, horizon: Sequence[int] = (), certified: int = 0) -> list[Job]:
    """The jobs of a report that renders the parts ``keys`` (in order): one per part, and with ``sampled`` the
    sampled-data bisections of ASSC and ASC, one long-horizon run per seed of ``horizon``, and ``certified``
    slices of t of eps_m's branch and bound, which the stability part then reads."""
    from assc_verify.stability import SAMPLED_CONTROLLERS

    extra = [f"sampled.{c}" for c in SAMPLED_CONTROLLERS] if sampled and "stability" in keys else []
    extra += [f"horizon.{k}" for k in horizon] if "stability" in keys else []
    extra += [f"certified.{k}" for k in range(certified)] if "stability" in keys else []
    jobs = [
        Job(
            key,
            f"[{i}/{len(keys)}] section '{key}'",
            JOB_COSTS.get(key, 1.0),
            tuple(extra) if key == "stability" else (),
        )
        for i, key in enumerate(keys, start=1)
    ]
    jobs += [
        Job(
            k,
            f"job '{k}': "
            + (
                "ASSC's weights over a long horizon"
                if k.startswith("horizon.")
                else "eps_m's certified branch and bound, one slice of t"
                if k.startswith("certified.")
                else "bisection of the sampled-data limit"
            ),
            JOB_COSTS.get(k.split(".")[0] if k.startswith(("horizon.", "certified.")) else k, 1.0),
        )
        for k in extra
    ]
    return jobs


def run_job(
    job: Job,
    out_dir: Path,
    opts: Any,
    robot: Any,
    workers: int,
    finish: Callable[..., Any],
    shared: dict[str, Any],
    progress: Progress,
) -> Any:
    """One job's value, in a worker process (or the caller's own when ``workers`` is 1): the part measured, then
    ``finish(key, measurement, out_dir, opts, robot, shared, progress, inner_workers)``.

    ``opts`` are the report's options (``samples``, ``seed``, ``batch_seeds``, ``stability_examples``,
    ``sampled_study``, ``horizon_duration``, ``horizon_seeds``, ``certify_slices``, ``certify_boxes``, ``robot``,
    ``duration``).  ``robot`` is the
    report's robot; None when it is another robot (``opts.robot``) and the jobs run in worker processes, which then
    load it themselves, because a URDF robot's model holds CasADi expressions, which do not travel between
    processes.
    """
    if robot is None:
        from assc_verify.plugins import resolve_with_task

        robot = resolve_with_task(opts.robot or "")
    if job.key.startswith("sampled."):
        from assc_verify.stability import SAMPLED_HORIZON
        from assc_verify.stability.sampled import sampled_limit

        return sampled_limit(job.key.split(".", 1)[1], horizon=SAMPLED_HORIZON, robot=robot)
    if job.key.startswith("horizon."):
        from assc_verify.stability.horizon import seed_horizon

        return seed_horizon(int(job.key.split(".", 1)[1]), opts.horizon_duration, robot=robot)
    if job.key.startswith("certified."):
        from assc_verify.stability.certified import certify_slice

        return certify_slice(int(job.key.split(".", 1)[1]), opts.certify_slices, opts.certify_boxes, robot=robot)
    inner = 1 if workers > 1 else None
    measured = MEASURES[job.key](opts, robot, shared, progress, inner, out_dir)
    return finish(job.key, measured, out_dir, opts, robot, shared, progress, inner)
