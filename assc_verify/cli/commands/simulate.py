"""``assc-verify simulate``: one closed-loop run of a controller, on the paper's robot or another."""

from __future__ import annotations

import argparse

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_FINDING, EXIT_OK
from assc_verify.cli.inputs import inconsistent_links, law_from_spec
from assc_verify.errors import OptionError


def load_change(text: str | None, duration: float) -> tuple[float, float]:
    """``--load-change T:FACTOR`` (or ``none``) as (time [s], factor); the paper's 30:2 without it."""
    if text is None:  # the paper's: load doubled at 30 s (no change in a shorter run)
        return 30.0, 2.0
    if text.strip().lower() == "none":
        return float("inf"), 1.0
    try:
        t_s, f_s = text.split(":")
        t, f = float(t_s), float(f_s)
    except ValueError:
        raise OptionError("--load-change", text, "expected T:FACTOR (e.g. 30:2) or none") from None
    if not (t >= 0 and t < float("inf") and f > 0 and f < float("inf")):
        raise OptionError("--load-change", text, "T must be >= 0 and FACTOR > 0, both finite")
    if t > duration:
        raise OptionError(
            "--load-change", text, f"T = {t:g} s is after the end of the run ({duration:g} s); use 'none' for no change"
        )
    return t, f


def run(args: argparse.Namespace) -> int:
    from assc_verify.cli.inputs import robot_of
    from assc_verify.simulation import Scenario
    from assc_verify.simulation.run import execute, plan

    # the robot first: a user's law is checked on the robot it will run on, its own n joints
    target = robot_of(args)
    ctrl = law_from_spec(args.controller, target)
    t_load, factor = load_change(args.load_change, args.duration)
    sc = Scenario(
        duration=args.duration,
        step=args.step,
        log_interval=args.log_interval,
        disturbance=args.disturbance,
        seed=args.seed,
        load_time=min(t_load, 1e12),
        load_factor=factor,
        control_period=args.sample_time,
        torque_limit=args.torque_limit,
        quantization=args.quantization,
    )
    # the inputs resolved once, by the library: the library's own Scorbot URDF, however it is named, is the
    # paper's robot; the engine is the library's choice, said before the run starts
    run_plan = plan(ctrl, sc, engine=args.engine, robot=target)
    robot = None if run_plan.robot.task is not None else run_plan.robot  # another robot than the paper's
    if robot is not None and args.plot is not None:
        raise OptionError("plot", args.plot, "the run figures are drawn for the paper's robot only")
    if args.plot is not None:
        from assc_verify.files import prepare_out_dir

        plot_dir = prepare_out_dir(args.plot, option="plot")
    if robot is not None:  # a robot without a circle to follow (one joint, singular at home) is refused first
        from assc_verify.kinematics.references import default_path

        default_path(robot)
    engine = run_plan.engine.name
    if engine != (args.engine or "fast"):
        from assc_verify.control.user import casadi_problem

        why = casadi_problem(ctrl, run_plan.robot)
        fmt.note(
            f"{ctrl.name} is NumPy-only (CasADi symbols: {why}): it runs on the reference engine"
            if why is not None and sc.quantization is None
            else "encoder quantisation runs on the reference engine"
        )
    long_run = engine == "reference" or args.duration > 20 or robot is not None
    if long_run and not args.json:
        where = f" ({robot.describe()})" if robot is not None else ""
        fmt.note(f"simulating {ctrl.name} for {args.duration:g} s on the {engine} engine{where} ...")
    bad = inconsistent_links(run_plan.robot.source, robot)
    run = execute(run_plan, progress=fmt.progress if engine == "reference" else None)
    s = run.summary()
    s["physically_consistent"] = not bad
    s["inconsistent_links"] = [{"name": a.name, "verdict": a.verdict} for a in bad]
    if args.plot is not None:
        from assc_verify.report import figures

        s["figures"] = [str(p) for p in figures.run_figures(run, plot_dir)]
    if args.json:
        fmt.print_json(s)
    else:
        fmt.simulate(s, run.metrics, args.plot)
    return EXIT_FINDING if s["diverged"] else EXIT_OK
