"""``assc-verify experiment``: the experiment of Sec. 3.2 on the emulated rig."""

from __future__ import annotations

import argparse

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_FINDING, EXIT_OK


def run(args: argparse.Namespace) -> int:
    from assc_verify.cli.inputs import robot_of
    from assc_verify.control import make_controller
    from assc_verify.experiment.emulate import run_experiment
    from assc_verify.experiment.hardware import DigitalLoop, Effects, ExperimentSetup, Hardware

    robot = robot_of(args)
    ctrl = make_controller(args.controller)
    hw = Hardware(encoder_counts=args.counts, supply_voltage=args.supply)
    loop = DigitalLoop(period=args.period, delay=args.delay, velocity_filter_hz=args.velocity_filter,
                       torque_map=args.torque_map)  # fmt: skip
    effects = Effects().without(*[w.strip() for w in args.without.split(",") if w.strip()])
    setup = ExperimentSetup(duration=args.duration, warm_start=args.warm_start, seed=args.seed)
    if args.plot is not None:
        from assc_verify.files import prepare_out_dir

        plot_dir = prepare_out_dir(args.plot, option="plot")
    if not args.json:
        fmt.note(f"emulating {ctrl.name} for {args.duration:g} s at a {args.period:g} s period ...")
    ex = run_experiment(ctrl, setup=setup, hardware=hw, loop=loop, effects=effects, robot=robot)
    s = ex.summary()
    if args.plot is not None:
        from assc_verify.experiment.hardware import PAPER_BOUNDS
        from assc_verify.report import figures

        tc = setup.convergence_time
        bounds = PAPER_BOUNDS if ctrl.name == "assc" and robot.n == len(PAPER_BOUNDS) else None  # its 3 joints'
        s["figures"] = [
            str(figures.experiment_errors(ex, plot_dir / "errors.png", f"emulated experiment: {ctrl.name}",
                                          bounds)),
            str(figures.experiment_duty({ctrl.name: ex}, plot_dir / "duty.png",
                                        (min(tc, args.duration), min(tc + 1.0, args.duration)))),
        ]  # fmt: skip
    if args.json:
        fmt.print_json(s)
    else:
        fmt.experiment(s, setup.convergence_time)
    return EXIT_FINDING if s["diverged"] else EXIT_OK
