"""``assc-verify stability``: the UUB constants, the counterexample searches, the derivation steps and the
sampled-data limit (the paper's), or with ``--robot`` the n-joint argument on another robot."""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import Any

from assc_verify.cli import format as fmt
from assc_verify.cli.exits import EXIT_OK
from assc_verify.cli.inputs import inconsistent_links

# options that apply only with another one (given without it they would be ignored), and their defaults
NEEDS = {
    "setpoint": ("lyapunov", None),
    "rate": ("lyapunov", 2.0),
    "outside_error": ("lyapunov", 0.0),
    "outside_rate": ("lyapunov", 0.0),
    "outside_signal": ("lyapunov", None),
    "plot": ("lyapunov", None),
    "angles": ("lyapunov", None),
    "boxes": ("certify", 8000),
}


def _options_that_apply(args: argparse.Namespace) -> None:
    """Refuse an option given without the one it applies with; fill in the others' defaults.

    Raises:
        OptionError: naming the option and the one it needs.
    """
    from assc_verify.certify.bnb import box_budget
    from assc_verify.errors import OptionError

    for name, (needs, default) in NEEDS.items():
        value = getattr(args, name)
        if value is None:
            setattr(args, name, default)
        elif not getattr(args, needs):
            flag, other = f"--{name.replace('_', '-')}", f"--{needs}"
            raise OptionError(flag, value, f"applies only with {other} (without it, it would be ignored)")
    box_budget(args.boxes, "--boxes")  # before the search, not after it


def run(args: argparse.Namespace) -> int:
    from assc_verify.stability import Domain, analyse

    _options_that_apply(args)
    if args.lyapunov is not None or args.controller is not None:
        return _candidate(args)
    from assc_verify.cli.inputs import is_default, robot_of

    dom = Domain(e_max=args.e_max, de_max=args.de_max)
    robot = robot_of(args)
    if not is_default(robot):
        if args.certify:
            from assc_verify.errors import OptionError

            raise OptionError("--certify", args.robot, "certifies the paper's robot only (leave out --robot)")
        from assc_verify.kinematics.references import default_path

        default_path(robot)  # a robot without a circle to follow is refused before the analysis compiles
        inconsistent_links(robot.source, robot)
        if not args.json:
            fmt.note(f"{robot.describe()}: compiling the n-joint closed loop and its Lyapunov derivative ...")
    # one analysis for every robot: the same constants, searches for dL/dt > 0 and derivation checks
    res = analyse(
        robot=robot,
        examples=args.examples, seed=args.seed, sampled=not args.skip_sampled, domain=dom, progress=fmt.progress,
        certify=args.certify, certify_boxes=args.boxes,
    )  # fmt: skip
    d = res.to_dict()
    if args.json:
        fmt.print_json(d)
    else:
        fmt.stability(d)
    return EXIT_OK


def _candidate(args: argparse.Namespace) -> int:
    """``--controller LAW --lyapunov FILE.py:V``: the candidate's exact dV/dt along the law's closed loop, searched
    for states where it is positive (:mod:`assc_verify.stability.candidate`)."""
    import numpy as np

    from assc_verify.cli.exits import EXIT_FINDING
    from assc_verify.cli.inputs import law_from_spec, robot_of
    from assc_verify.errors import OptionError
    from assc_verify.stability.candidate import Region, certify_decrease, load_candidate, search_decrease

    if args.lyapunov is None or args.controller is None:
        missing = "--lyapunov" if args.lyapunov is None else "--controller"
        raise OptionError(missing, None, "give both --controller LAW and --lyapunov FILE.py:V")
    plot_dir = None
    if args.plot is not None:
        from assc_verify.files import prepare_out_dir

        plot_dir = prepare_out_dir(args.plot, option="plot")
    robot = robot_of(args)
    law = law_from_spec(args.controller, robot)  # a user's law checked on this robot, its own n joints
    V = load_candidate(args.lyapunov)
    setpoint = None
    if args.setpoint is not None:
        try:
            setpoint = [float(v) for v in args.setpoint.split(",")]
        except ValueError:
            raise OptionError("--setpoint", args.setpoint, "expected joint angles [rad], comma-separated") from None
        if len(setpoint) != robot.n or not all(np.isfinite(setpoint)):
            raise OptionError("--setpoint", args.setpoint, f"needs {robot.n} finite angles for {robot.name}")
    signal, bound = "", 0.0
    if args.outside_signal is not None:
        signal, _, r = args.outside_signal.rpartition(":")
        try:
            bound = float(r)
        except ValueError:
            bound = float("nan")
        if not signal.isidentifier() or not (0 <= bound < float("inf")):
            raise OptionError("--outside-signal", args.outside_signal, "expected NAME:R, R a finite number >= 0")
    region = Region.of_robot(
        robot, rate=args.rate, t_max=0.0 if setpoint is not None else 50.0, outside_error=args.outside_error,
        outside_rate=args.outside_rate, signal=signal, outside_signal=bound,
    )  # fmt: skip
    if args.angles is not None:
        lo, hi = _angle_box(args.angles, robot)
        region = dataclasses.replace(region, phi_lower=lo, phi_upper=hi)
    name = args.lyapunov.rpartition(":")[2]
    res = search_decrease(law, V, robot, region, setpoint=setpoint, examples=args.examples, seed=args.seed, name=name)
    d = res.to_dict()
    ok = res.decreases
    if args.certify:
        cert = certify_decrease(
            law, V, robot, region, setpoint=setpoint, max_boxes=args.boxes, progress=not args.json, name=name
        )
        d["certified"] = cert.to_dict()
        ok = ok and cert.verdict == "decreases"
    if plot_dir is not None:
        d["figure"] = str(_plane_figure(d, law, V, robot, region, setpoint, name, plot_dir))
    if args.json:
        fmt.print_json(d)
    else:
        fmt.candidate(d, robot)
    return EXIT_OK if ok else EXIT_FINDING


def _plane_figure(
    d: dict[str, Any], law: Any, V: Any, robot: Any, region: Any, setpoint: Any, name: str, folder: Any
) -> Any:
    """candidate_dVdt.png: dV/dt over a plane of rates at the counterexample, else at the state of the
    certificate's largest value, else at rest at the set point (or the angle box's centre)."""
    import numpy as np

    from assc_verify.report import figures
    from assc_verify.stability.candidate import rate_plane

    cert = d.get("certified") or {}
    state = d["counterexample"] or cert.get("state")
    where = "the counterexample" if state is not None else "at rest"
    if state is None and cert.get("best") is not None:
        state, where = cert["best"], "the certificate's largest dV/dt"
    if state is None:
        mid = 0.5 * (np.asarray(region.phi_lower) + np.asarray(region.phi_upper))
        phi = np.asarray(setpoint, dtype=float) if setpoint is not None else mid
        phi = np.clip(phi, region.phi_lower, region.phi_upper)
        state = {"t": 0.0, "phi": phi.tolist(), "dphi": [0.0] * robot.n, "W": [0.0] * law.weight_count(robot.n)}
    plane = rate_plane(law, V, robot, state, setpoint=setpoint, rate=region.rate, name=name)
    ball = region.outside_rate if (robot.n == 2 and setpoint is not None) else 0.0
    return figures.candidate_rate_plane(plane, folder / "candidate_dVdt.png", outside_rate=ball, where=where)


def _angle_box(text: str, robot: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``--angles LO:HI,...`` (one value: that angle fixed) as the region's joint box [rad].

    Raises:
        OptionError: not one finite LO <= HI (or a value) per joint.
    """
    from assc_verify.errors import OptionError

    lo, hi = [], []
    parts = text.split(",")
    try:
        for part in parts:
            a, _, b = part.partition(":")
            lo.append(float(a))
            hi.append(float(b) if b else float(a))
    except ValueError:
        raise OptionError("--angles", text, "expected LO:HI (or one value) per joint [rad], comma-separated") from None
    if len(lo) != robot.n or not all(map(math.isfinite, lo + hi)) or any(a > b for a, b in zip(lo, hi, strict=True)):
        raise OptionError("--angles", text, f"needs {robot.n} finite ranges LO:HI with LO <= HI for {robot.name}")
    return tuple(lo), tuple(hi)
