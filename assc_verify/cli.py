"""Command line: ``assc-verify report | crosscheck | trajectory | simulate | stability | robustness | audit | ...``.

Argument parsing and printing only; every computation lives in the library.
Exit codes: 0 success (and, for ``crosscheck``, agreement), 1 a check that
ran and found a disagreement, 2 bad input (one line on stderr), 70 an internal
error (one line; ``ASSC_VERIFY_DEBUG=1`` shows the traceback), 74 the output
cannot be written (a full disk, a closed standard output), 130 interrupted,
141 standard output closed by its reader (``| head``: quietly, as other tools do).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from assc_verify.errors import AsscError, OptionError, Terminated

EXIT_OK, EXIT_FINDING, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERNAL, EXIT_OUTPUT, EXIT_INTERRUPTED, EXIT_PIPE, EXIT_TERMINATED = 70, 74, 130, 141, 143
# library parameter names whose command-line option has another name
_ALIASES = {
    "control_period": "sample_time",
    "load_time": "load_change",
    "load_factor": "load_change",
    "encoder_counts": "counts",
    "supply_voltage": "supply",
    "velocity_filter_hz": "velocity_filter",
    "effect": "without",
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments in one line (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {_cut(message)} (see {self.prog} --help)\n")


def _nonneg_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def _positive_int(text: str) -> int:
    value = _nonneg_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def _urdf_arg(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path is not a URDF file")
    return text


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="assc-verify", description="Check the ASSC Scorbot-ER paper model by model and claim by claim.")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    r = sub.add_parser("report", help="write the verification report (Markdown, figures, results.json)")
    r.add_argument(
        "--out",
        default=None,
        help="output folder (default: report/, or report_beyond/ with --robot); built beside it and moved into "
        "place when complete, replacing an older report",
    )
    r.add_argument(
        "--robot",
        action="append",
        default=None,
        help="instead of the paper's report, 'beyond the paper': ASSC on another robot (example-robot-data name "
        "or URDF file; repeat for several, e.g. --robot ur5 --robot panda)",
    )
    r.add_argument(
        "--duration", type=_positive_float, default=50.0, help="with --robot: simulated time [s] (default 50)"
    )
    r.add_argument("--samples", type=_positive_int, default=2000, help="cross-check samples (default 2000)")
    r.add_argument("--seed", type=_nonneg_int, default=0, help="random seed (default 0)")
    r.add_argument("--urdf", type=_urdf_arg, default=None, help="URDF to check (default: the library's Scorbot-ER)")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="processes the report's jobs run in (default: the machine's cores, at most 2; 1: one after another)",
    )
    r.add_argument(
        "--robustness",
        default=None,
        help="folder of an 'assc-verify robustness --out DIR' sweep, for the claims table's robustness column",
    )

    c = sub.add_parser("crosscheck", help="compare eq. (18) with a URDF through Pinocchio")
    c.add_argument("--urdf", type=_urdf_arg, default=None, help="URDF file (default: the library's Scorbot-ER)")
    c.add_argument(
        "--model",
        default=None,
        metavar="MODULE.py:NAME",
        help="your own closed form instead of eq. (18): NAME(phi, dphi) -> (M, C, G[, F]) in NumPy, "
        "optional ANGLE_MAP (phi = ANGLE_MAP q) in the module; needs --urdf",
    )
    c.add_argument(
        "--engine",
        choices=("pinocchio", "mujoco"),
        default="pinocchio",
        help="pinocchio (default): the model against the URDF in Pinocchio; mujoco: MuJoCo's M and bias forces "
        "against Pinocchio's and the robot's model (needs the mujoco extra)",
    )
    c.add_argument(
        "--robot",
        default=None,
        help="with --engine mujoco: an example-robot-data robot (ur5, panda, ...) instead of --urdf",
    )
    c.add_argument("--samples", type=_positive_int, default=1000, help="random samples (default 1000)")
    c.add_argument("--seed", type=_nonneg_int, default=0, help="random seed (default 0)")
    c.add_argument("--json", action="store_true", help="print one JSON object")

    t = sub.add_parser("trajectory", help="joint references of the paper's circle, eq. (19), by CasADi IK")
    t.add_argument("--rate", type=_positive_float, default=100.0, help="samples per second [Hz] (default 100)")
    t.add_argument("--duration", type=_positive_float, default=50.0, help="duration [s] (default 50)")
    t.add_argument("--elbow", choices=("up", "down"), default="up", help="elbow branch (default up)")
    t.add_argument(
        "--out",
        default=None,
        help="CSV file: t, phi1..3, dphi1..3, ddphi1..3 (paper angles); an existing file is overwritten",
    )
    t.add_argument("--json", action="store_true", help="print one JSON object")

    m = sub.add_parser("simulate", help="closed-loop run of a controller on the paper's scenario")
    m.add_argument("--controller", required=True, help="assc, asc, ctc, pdg or smc")
    m.add_argument("--duration", type=_positive_float, default=50.0, help="simulated time [s] (default 50)")
    m.add_argument("--step", type=_positive_float, default=2e-4, help="RK4 step [s] (default 2e-4)")
    m.add_argument(
        "--sample-time",
        type=_positive_float,
        default=None,
        help="sampled-data control period [s], zero-order hold (reference engine); default continuous",
    )
    m.add_argument("--log-interval", type=_positive_float, default=0.01, help="logging interval [s] (default 0.01)")
    m.add_argument("--disturbance", choices=("uniform", "sine", "none"), default="uniform")
    m.add_argument("--seed", type=_nonneg_int, default=0)
    m.add_argument(
        "--load-change", default=None, help="T:FACTOR, or 'none' (default 30:2, the paper's); T within the run"
    )
    m.add_argument(
        "--engine",
        choices=("fast", "reference", "robot"),
        default=None,
        help="fast (default: the compiled engine, any robot), reference (the paper's robot: NumPy law, Pinocchio's "
        "ABA), or robot (the compiled engine with the Fourier series of the Newton IK on every robot)",
    )
    m.add_argument(
        "--robot",
        default=None,
        help="another robot: an example-robot-data name (ur5, panda, ...); it follows a 0.05 m, 50 s circle "
        "about its tool at its home pose",
    )
    m.add_argument("--urdf", type=_urdf_arg, default=None, help="another robot from a URDF file (like --robot)")
    m.add_argument("--torque-limit", type=_positive_float, default=None, help="actuator limit |tau_i| [N m]")
    m.add_argument(
        "--quantization",
        type=_positive_float,
        default=None,
        help="encoder resolution on phi [rad] (reference engine); default exact",
    )
    m.add_argument("--plot", default=None, help="folder for the run's figures")
    m.add_argument("--json", action="store_true", help="print one JSON object")

    b = sub.add_parser("stability", help="UUB constants, Lyapunov searches, derivation steps, sampled-data limit")
    b.add_argument("--examples", type=_positive_int, default=300, help="hypothesis examples per search (default 300)")
    b.add_argument("--seed", type=_nonneg_int, default=0)
    b.add_argument("--skip-sampled", action="store_true", help="skip the sampled-data study (about a minute)")
    b.add_argument("--e-max", type=_positive_float, default=0.02, help="operating domain: |e_i| bound [rad]")
    b.add_argument("--de-max", type=_positive_float, default=0.2, help="operating domain: |de_i| bound [rad/s]")
    b.add_argument(
        "--robot",
        default=None,
        help="another robot (example-robot-data name or URDF file): its UUB constants and a random search "
        "for a counterexample, n-joint ASSC with the paper's gains",
    )
    b.add_argument("--samples", type=_positive_int, default=4000, help="with --robot: states searched (default 4000)")
    b.add_argument("--json", action="store_true", help="print one JSON object")

    w = sub.add_parser(
        "robustness", help="re-judge the claims over the assumed values' plausible ranges (Dask, resumable)"
    )
    w.add_argument(
        "--claims", default="*", help="comma-separated patterns on claim ids, e.g. 'sim.*,stab.beta' (default all)"
    )
    w.add_argument("--samples", type=_positive_int, default=64, help="design points (default 64)")
    w.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the design and of the disturbances")
    w.add_argument("--method", choices=("sobol", "lhs"), default="sobol", help="space-filling design (default sobol)")
    where = w.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="worker processes of the local Dask cluster (default: cores)",
    )
    where.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, tcp://HOST:PORT")
    where.add_argument("--serial", action="store_true", help="every task in this process, without Dask")
    w.add_argument(
        "--out",
        default="robustness",
        help="folder of the stored tasks, robustness.json and figures (default robustness/)",
    )
    w.add_argument(
        "--printing-precision",
        action="store_true",
        help="also vary the paper's printed kappas by half a unit of their last digit",
    )
    w.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="NAME=LOW:HIGH[:SCALE]",
        help="replace an assumption's plausible range (repeatable), e.g. asc.beta0=0.2:1:log",
    )
    w.add_argument("--list", action="store_true", help="list the assumptions and their ranges, and exit")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.add_argument("--json", action="store_true", help="print one JSON object")

    x = sub.add_parser(
        "experiment", help="the experiment of Sec. 3.2 emulated: geared DC motors, H-bridge, encoders, digital loop"
    )
    x.add_argument("--controller", default="assc", help="assc, asc, ctc, pdg or smc (default assc)")
    x.add_argument("--period", type=_positive_float, default=0.01, help="control period [s] (default 0.01)")
    x.add_argument("--duration", type=_positive_float, default=50.0, help="emulated time [s] (default 50)")
    x.add_argument(
        "--counts", type=_positive_float, default=80.0, help="encoder counts per motor revolution after quadrature"
    )
    x.add_argument("--supply", type=_positive_float, default=12.0, help="H-bridge supply [V] (default 12)")
    x.add_argument("--delay", action="store_true", help="apply each command one period late")
    x.add_argument(
        "--velocity-filter", type=_positive_float, default=None, help="low-pass cut-off on the velocity [Hz]"
    )
    x.add_argument("--warm-start", choices=("sim", "zero"), default="sim", help="initial weights (default sim)")
    x.add_argument("--torque-map", choices=("model", "linear"), default="model", help="torque to voltage")
    x.add_argument(
        "--without",
        default="",
        help="comma-separated actuator effects to switch off: back_emf, rotor_inertia, inductance, saturation, "
        "encoder, pwm, gear_losses",
    )
    x.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the simulation whose weights start the run")
    x.add_argument("--plot", default=None, help="folder for the run's figures")
    x.add_argument("--json", action="store_true", help="print one JSON object")

    g = sub.add_parser("codegen", help="the control step as C (CasADi), checked on the host and on a Cortex-M4F")
    g.add_argument("--controller", default="assc", help="assc, asc, ctc, pdg or smc (default assc)")
    g.add_argument("--precision", choices=("single", "double"), default="single", help="C float type (default single)")
    g.add_argument("--out", default="codegen", help="folder for the C files (default codegen/)")
    g.add_argument("--no-target", action="store_true", help="skip the Cortex-M4F build and QEMU run")
    g.add_argument("--json", action="store_true", help="print one JSON object")

    a = sub.add_parser("audit", help="inertia audit of any URDF (or an example-robot-data robot)")
    src = a.add_mutually_exclusive_group(required=True)
    src.add_argument("--urdf", type=_urdf_arg, help="URDF file")
    src.add_argument(
        "--robot",
        help="example-robot-data robot, by file stem (e.g. ur5_robot, talos_full_v2), or package/stem where "
        "two files share a stem (e.g. anymal_b_simple_description/anymal)",
    )
    a.add_argument("--json", action="store_true", help="print one JSON object")

    v = sub.add_parser("validate-params", help="the paper's kappas: rigid-body fit, identifiability, consistency")
    v.add_argument("--samples", type=_positive_int, default=200, help="regressor samples (default 200)")
    v.add_argument("--seed", type=_nonneg_int, default=0)
    v.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="processes sharing the envelope fits' IPOPT starts (default: the machine's cores, at most 2)",
    )
    v.add_argument("--json", action="store_true", help="print one JSON object")

    u = sub.add_parser("make-urdf", help="regenerate the Scorbot-ER URDF from the paper's parameters")
    u.add_argument(
        "--out", default=None, help="file to write (default: print to stdout); an existing file is overwritten"
    )
    u.add_argument("--check", action="store_true", help="exit 1 if --out (or the library's URDF) differs")
    return p


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _cmd_report(args: argparse.Namespace) -> int:
    from assc_verify.report.build import ReportOptions, write_report

    if args.robot:
        from assc_verify.report.beyond import write_robot_report

        if args.urdf is not None or args.robustness is not None:
            raise OptionError("robot", args.robot[0], "cannot be combined with --urdf or --robustness")
        res = write_robot_report(
            args.robot,
            args.out or "report_beyond",
            duration=args.duration,
            seed=args.seed,
            progress=None if args.quiet else _progress,
        )
        v = res["verdicts"]
        print(
            f"wrote {res['report_md']} and {res['results_json']}: {v['confirmed']} confirmed, {v['refuted']} refuted "
            f"({res['wall_time_s']:.0f} s)"
        )
        return EXIT_OK
    args.out = args.out or "report"

    opts = ReportOptions(
        samples=args.samples,
        seed=args.seed,
        urdf=Path(args.urdf) if args.urdf else None,
        robustness=Path(args.robustness) if args.robustness else None,
        workers=args.workers,
    )
    summary = write_report(args.out, opts, None if args.quiet else _progress)
    v = summary.verdicts
    print(
        f"wrote {summary.report_md}, {summary.results_json} and {len(summary.figures)} figures "
        f"in {summary.wall_time_s:.1f} s: {v['confirmed']} confirmed, {v['refuted']} refuted, "
        f"{v['not checkable']} not checkable"
    )
    return EXIT_OK


def _fmt_phi(x: list[float]) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in x) + "]"


def _cmd_crosscheck(args: argparse.Namespace) -> int:
    from assc_verify.model.crosscheck import crosscheck
    from assc_verify.model.pinocchio_model import RigidBodyModel

    if args.engine == "mujoco":
        return _crosscheck_mujoco(args)
    if args.robot is not None:
        raise OptionError("robot", args.robot, "is for --engine mujoco; give the Scorbot's URDF with --urdf")
    if args.model is not None:
        from assc_verify.dynamics.user import load_user_model

        if args.urdf is None:
            raise OptionError("model", args.model, "needs --urdf, the robot the closed form describes")
        model = RigidBodyModel.from_urdf(args.urdf)
        user = load_user_model(args.model, model.nv)
        for note in model.notes:
            print(f"assc-verify crosscheck: warning: {note}", file=sys.stderr)
        res = crosscheck(model, user, samples=args.samples, seed=args.seed)
    else:
        from assc_verify.robots.scorbot.eq18_check import paper_crosscheck_inputs

        model, closed_form = paper_crosscheck_inputs(args.urdf)
        for note in model.notes:
            print(f"assc-verify crosscheck: warning: {note}", file=sys.stderr)
        res = crosscheck(model, closed_form, samples=args.samples, seed=args.seed)
    if args.json:
        from assc_verify.report.build import to_jsonable

        print(json.dumps(to_jsonable(res.to_dict()), indent=2))
    else:
        _print_crosscheck(res, "model" if args.model is not None else "paper")
    return EXIT_OK if res.agree else EXIT_FINDING


def _crosscheck_mujoco(args: argparse.Namespace) -> int:
    from assc_verify.model.mujoco_check import mujoco_crosscheck
    from assc_verify.robot import load_robot
    from assc_verify.robots.scorbot.robot import scorbot

    if args.model is not None:
        raise OptionError("model", args.model, "is for --engine pinocchio")
    if args.robot is not None and args.urdf is not None:
        raise OptionError("robot", args.robot, "give --robot or --urdf, not both")
    if args.robot is not None:
        robot = load_robot(args.robot)
    elif args.urdf is not None and Path(args.urdf).resolve() != _scorbot_path().resolve():
        robot = load_robot(args.urdf)
    else:
        robot = scorbot(args.urdf)
    res = mujoco_crosscheck(robot, samples=args.samples, seed=args.seed)
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
    else:
        print(f"MuJoCo against Pinocchio and {robot.dynamics.name}: {robot.describe()}")
        print(f"  {res.samples} samples, seed {res.seed}; agreement when max error <= {res.rtol:g} x the term's scale")
        for k in res.max_rel:
            print(f"  {k:<5} vs Pinocchio {res.max_rel[k]:.2e}   vs the model {res.max_rel_model[k]:.2e}")
        print("AGREE" if res.agree else "DISAGREE")
    return EXIT_OK if res.agree else EXIT_FINDING


def _scorbot_path() -> Path:
    from assc_verify.robots.scorbot.urdf import default_urdf_path

    return default_urdf_path()


def _print_crosscheck(res: Any, side: str) -> None:
    """The cross-check as text; ``side`` names the closed form's column ("paper" for eq. (18), "model")."""
    t = res.tolerance
    print(f"Cross-check of {res.extra['model']} against {res.urdf}")
    print(f"  {res.samples} samples, seed {res.seed}; a term agrees when max error <= {t.rtol:g} x its scale")
    print(f"  {'term':<6}{'max abs err':>14}{'max rel err':>14}  agrees")
    for name, term in res.terms.items():
        print(f"  {name:<6}{term.max_abs_err:>14.2e}{term.max_rel_err:>14.2e}  {'yes' if term.agree else 'NO'}")
    sym, pd = res.symmetric, res.positive_definite
    print(
        f"  M symmetric: {side} {sym['paper']}, URDF {sym['urdf']}; positive definite: {side} {pd['paper']}, "
        f"URDF {pd['urdf']} (smallest eigenvalue: {side} {res.min_eigenvalue['paper']:.4g}, "
        f"URDF {res.min_eigenvalue['urdf']:.4g} kg m^2)"
    )
    print(
        f"  Property 2, dM/dt - 2C skew: {side} {res.skew_paper.holds} (max |N+N^T| {res.skew_paper.max_abs:.1e}), "
        f"URDF {res.skew_urdf.holds} ({res.skew_urdf.max_abs:.1e})"
    )
    print(
        f"  C is the Christoffel matrix of M: {side} {res.christoffel_paper.holds}, URDF {res.christoffel_urdf.holds}"
    )
    print(
        f"  G is the gradient of a potential: {res.gravity.is_gradient}; "
        f"of the URDF's potential: {res.gravity.matches_urdf_potential}"
    )
    p1 = res.property1
    print(
        f"  Property 1: m_min {p1.m_min.value:.5g}, m_max {p1.m_max.value:.5g} kg m^2; "
        f"||C|| <= {p1.c_C.value:.5g} ||dphi||, b_C {p1.b_C.value:.5g} for |dq_i| <= {max(p1.velocity_box):g} rad/s; "
        f"b_G {p1.b_G.value:.5g} N m" + (" (sampled)" if p1.grid == 0 else "")
    )
    if "regressor_residual" in res.extra:
        x = res.extra
        print(
            f"  rigid body of the URDF's structure: {x['fits_structure']} (regressor fit residual "
            f"{x['regressor_residual']:.2e}, rank {x['regressor_rank']} of {x['regressor_parameters']})"
        )
    if res.agree:
        print(f"AGREE: every term within tolerance ({res.wall_time_s:.2f} s)")
    else:
        for name in res.disagreeing:
            term = res.terms[name]
            print(
                f"DISAGREE {name}: max rel error {term.max_rel_err:.2e} at sample {term.worst_sample}, "
                f"phi {_fmt_phi(term.worst_phi)} rad, dphi {_fmt_phi(term.worst_dphi)} rad/s"
            )


def _cmd_trajectory(args: argparse.Namespace) -> int:
    import numpy as np

    from assc_verify.files import check_output_path, write_user_text
    from assc_verify.trajectory import sample_trajectory

    if args.out is not None:
        if Path(args.out).is_dir():
            raise OptionError("--out", args.out, "is a directory; give a file name")
        check_output_path(args.out, "--out")  # before the IK runs
    traj = sample_trajectory(duration=args.duration, rate=args.rate, elbow=args.elbow)
    if args.out is not None:
        header, data = traj.csv_rows()
        text = io.StringIO()
        np.savetxt(text, data, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        write_user_text(args.out, text.getvalue(), "--out")
    s = traj.summary()
    if args.json:
        s["csv"] = args.out
        print(json.dumps(s, indent=2))
    else:
        print(f"eq. (19) circle, {s['n_samples']} samples over {s['duration_s']:g} s, elbow {s['elbow']}")
        print(f"  max |FK(q) - p| (Pinocchio FK): {s['max_fk_residual']:.2e} m")
        print(f"  min singular value of J: {s['min_singular_value']:.4g} m/rad at t = {s['t_min_singular_value']:g} s")
        print(f"  within joint limits: {s['within_limits']}")
        print(f"  phi min {_fmt_phi(s['phi_min'])} rad, max {_fmt_phi(s['phi_max'])} rad")
        print(f"  |dphi| max {_fmt_phi(s['dphi_max_abs'])} rad/s, |ddphi| max {_fmt_phi(s['ddphi_max_abs'])} rad/s^2")
        print(f"  wall time {s['wall_time_s']:.3f} s" + (f"; wrote {args.out}" if args.out else ""))
    return EXIT_OK


def _warn_if_inconsistent(source: Any, robot: Any) -> list[Any]:
    """The URDF's links that no rigid body can have (the audit's test), said in one warning line on stderr:
    the commands run with them as given (documented), and the JSON of ``simulate`` flags them."""
    from assc_verify.model.audit import inconsistent_links

    bad = inconsistent_links(source)
    if bad:
        listed = "; ".join(f"{a.name}: {a.verdict.removeprefix('inconsistent: ')}" for a in bad)
        print(
            f"warning: {len(bad)} link(s) of {robot.name if robot else 'the robot'} are not physically consistent "
            f"({listed}); the run uses them as given (assc-verify audit says more)",
            file=sys.stderr,
        )
    return bad


def _load_change(text: str | None, duration: float) -> tuple[float, float]:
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


def _cmd_simulate(args: argparse.Namespace) -> int:
    from assc_verify.control import make_controller
    from assc_verify.simulation import Scenario

    ctrl = make_controller(args.controller)
    t_load, factor = _load_change(args.load_change, args.duration)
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
    if args.robot is not None and args.urdf is not None:
        raise OptionError("robot", args.robot, "give --robot or --urdf, not both")
    from assc_verify.simulation.run import execute, plan

    # the inputs resolved once, by the library: the library's own Scorbot URDF, however it is named, is the
    # paper's robot; the engine is the library's choice, said before the run starts
    run_plan = plan(ctrl, sc, engine=args.engine, robot=args.robot if args.robot is not None else args.urdf)
    robot = None if run_plan.robot.task is not None else run_plan.robot  # another robot than the paper's
    if robot is not None and args.plot is not None:
        raise OptionError("plot", args.plot, "the run figures are drawn for the paper's robot only")
    if args.plot is not None:
        from assc_verify.files import prepare_out_dir

        plot_dir = prepare_out_dir(args.plot, option="plot")
    engine = run_plan.engine.name
    if engine != (args.engine or "fast"):
        print("sampled-data control and quantisation run on the reference engine", file=sys.stderr)
    if robot is not None:  # a robot without a circle to follow (one joint, singular at home) is refused first
        from assc_verify.kinematics.references import default_path

        default_path(robot)
    long_run = engine == "reference" or args.duration > 20 or robot is not None
    if long_run and not args.json:
        where = f" ({robot.describe()})" if robot is not None else ""
        print(f"simulating {ctrl.name} for {args.duration:g} s on the {engine} engine{where} ...", file=sys.stderr)
    bad = _warn_if_inconsistent(run_plan.robot.source, robot)
    run = execute(run_plan, progress=_progress if engine == "reference" else None)
    s = run.summary()
    s["physically_consistent"] = not bad
    s["inconsistent_links"] = [{"name": a.name, "verdict": a.verdict} for a in bad]
    if args.plot is not None:
        from assc_verify.report import figures

        s["figures"] = [str(p) for p in figures.run_figures(run, plot_dir)]
    if args.json:
        from assc_verify.report.build import to_jsonable

        print(json.dumps(to_jsonable(s), indent=2))
    else:
        m = run.metrics

        def num(name: str, fmt: str, factor: float = 1.0) -> str:
            v = getattr(m, name)
            return "n/a" if v is None else format(v * factor, fmt)

        print(
            f"{s['controller']} on the {s['engine']} engine: {s['duration_s']:g} s at step {s['step_s']:g} s, "
            f"wall {s['wall_time_s']:.2f} s (real-time factor {s['real_time_factor']:.1f})"
        )
        if s["diverged"]:
            print(f"DIVERGED at t = {s['diverged_at_s']:.4g} s")
        print(
            f"  RMS |e| {m.rms_error:.4g} rad; after t = {m.convergence_time:g} s: max |e| "
            f"{num('max_error_after_convergence', '.3g')} rad, "
            f"max |ebar| {num('max_sync_error_after_convergence', '.3g')} rad, "
            f"max Cartesian error {num('max_cartesian_error_after_convergence', '.3g', 1e3)} mm"
        )
        print(
            f"  chattering: total variation {num('chattering_tv', '.4g')} N m/s, energy above "
            f"{m.chattering_cutoff:g} Hz {num('chattering_hf_energy', '.3g')} N^2 m^2; "
            f"peak torque {m.peak_torque:.4g} N m; final ||W_hat|| {m.final_weight_norm:.4g}"
        )
        for reason in sorted(set(m.unavailable.values())):
            names = ", ".join(k for k, v in m.unavailable.items() if v == reason)
            print(f"  not available ({reason}): {names}")
        if m.approximation_error_final is not None:
            print(
                f"  ||psi - psi_hat||: final {m.approximation_error_final:.3g}, "
                f"smallest {m.approximation_error_min:.3g} N m"
            )
        if args.plot is not None:
            print(f"  figures in {args.plot}")
    return EXIT_FINDING if s["diverged"] else EXIT_OK


def _cmd_stability(args: argparse.Namespace) -> int:
    from assc_verify.report.build import to_jsonable
    from assc_verify.stability import Domain, analyse

    dom = Domain(e_max=args.e_max, de_max=args.de_max)
    if args.robot is not None:
        return _stability_robot(args, dom)
    res = analyse(examples=args.examples, seed=args.seed, sampled=not args.skip_sampled, domain=dom, progress=_progress)
    d = res.to_dict()
    if args.json:
        print(json.dumps(to_jsonable(d), indent=2))
        return EXIT_OK
    print(
        f"Wm = {d['Wm']:.4g}, eps_m = {d['eps_m']:.4g} N m, b_d = {d['b_d']:.4g} N m; beta needed eps_m + b_d = "
        f"{d['beta_proof']:.4g}, fuzzy beta in [{d['beta_range'][0]:.3g}, {d['beta_range'][1]:.3g}] N m"
    )
    print(f"eta1 = {d['eta1']:.4g}, eta2 = {d['eta2']:.4g}; corrected eta1 (fuzzy beta) = {d['corrected_eta1']:.4g}")
    for key, label in (
        ("paper_claim_holds", "claim as the proof assumes (beta = eps_m + b_d)"),
        ("fuzzy_beta_claim_holds", "claim for the fuzzy beta the paper runs"),
    ):
        print(f"{label}: {'holds (no counterexample found)' if d[key] else 'FAILS'}")
    for name, ce in d["counterexamples"].items():
        if ce is not None:
            print(
                f"  counterexample ({name}): ||s|| = {ce['s_norm']:.4g}, ||W~|| = {ce['Wt_norm']:.4g}, "
                f"dL/dt = {ce['dLdt']:.3g}, t = {ce['t']:.4g} s, tau_d = {_fmt_phi(ce['tau_d'])}"
            )
    print(f"corrected bound holds: {d['corrected_claim_holds']}")
    print(
        "equations as printed: "
        + ", ".join(f"({k}) {'holds' if v else 'does not hold'}" for k, v in d["equations"].items())
    )
    if d["max_stable_sample_time_s"] is not None:
        for name, v in d["max_stable_sample_time_s"].items():
            print(
                f"max stable ZOH period {name}: {v * 1e3:.3g} ms (simulation), "
                f"{d['max_stable_sample_time_linearised_s'][name] * 1e3:.3g} ms (linearised)"
            )
    return EXIT_OK


def _stability_robot(args: argparse.Namespace, dom: Any) -> int:
    from assc_verify.kinematics.references import default_path, fourier_reference
    from assc_verify.report.build import to_jsonable
    from assc_verify.robots.scorbot.robot import named_robot
    from assc_verify.stability.robot import robot_stability

    robot = named_robot(args.robot)
    reference = fourier_reference(robot, default_path(robot))  # a path it cannot follow is refused first
    _warn_if_inconsistent(robot.source, robot)
    if not args.json:
        print(f"{robot.describe()}: compiling the n-joint Lyapunov derivative ...", file=sys.stderr)
    res = robot_stability(robot, reference, domain=dom, samples=args.samples, seed=args.seed)
    d = res.to_dict()
    if args.json:
        print(json.dumps(to_jsonable(d), indent=2))
        return EXIT_OK
    print(
        f"{robot.name}, {robot.n} joints: Wm = {d['Wm']:.4g}, eps_m >= {d['eps_m']:.4g} N m (sampled), "
        f"b_d = {d['b_d']:.4g} N m; beta needed eps_m + b_d = {d['beta_proof']:.4g}, "
        f"fuzzy beta in [{d['beta_range'][0]:.3g}, {d['beta_range'][1]:.3g}] N m: "
        f"{'reaches it' if d['beta_condition'] else 'does NOT reach it'}"
    )
    print(f"eta1 = {d['eta1']:.4g}, eta2 = {d['eta2']:.4g}")
    print(
        f"dL/dt > 0 outside the bounds: {d['increasing_proof']} of {d['outside']} states with the proof's beta "
        f"(largest dL/dt {d['worst_dLdt_proof']:.3g}), {d['increasing_fuzzy']} with the fuzzy beta "
        f"(largest {d['worst_dLdt_fuzzy']:.3g})"
    )
    print(
        f"local search (Powell from the worst states, ||W~|| > eta2): largest dL/dt {d['refined_dLdt_proof']:.3g} "
        f"(proof's beta), {d['refined_dLdt_fuzzy']:.3g} (fuzzy beta)"
    )
    print(f"decrease outside the bounds: proof's beta {d['decrease_holds']}, fuzzy beta {d['decrease_holds_fuzzy']}")
    return EXIT_OK


def _parse_range(text: str) -> tuple[str, tuple[Any, ...]]:
    name, sep, rest = text.partition("=")
    parts = rest.split(":")
    if not sep or len(parts) not in (2, 3):
        raise OptionError("range", text, "give NAME=LOW:HIGH or NAME=LOW:HIGH:SCALE")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise OptionError("range", text, "LOW and HIGH must be numbers") from None
    return name.strip(), (low, high, *parts[2:])


def _cmd_robustness(args: argparse.Namespace) -> int:
    from assc_verify.study.assumptions import assumptions
    from assc_verify.study.sweep import sweep

    if args.list:
        table = assumptions(printing_precision=args.printing_precision, include_numerical=True)
        if args.json:
            print(json.dumps([{**a.to_dict(), "swept": a.swept} for a in table], indent=2))
            return EXIT_OK
        for a in table:
            swept = "" if a.swept else "  (numerical setting, not swept)"
            print(f"{a.name:32} {a.default:<10g} [{a.low:g}, {a.high:g}] {a.scale:6} {a.unit:10} {a.reason}{swept}")
        return EXIT_OK
    ranges = dict(_parse_range(t) for t in args.range)
    res = sweep(
        args.claims,
        samples=args.samples,
        seed=args.seed,
        method=args.method,
        workers=args.workers,
        scheduler=args.scheduler,
        serial=args.serial,
        out=args.out,
        printing_precision=args.printing_precision,
        ranges=ranges,
        progress=not args.quiet,
    )
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
        return EXIT_OK
    robust = sum(c.robust for c in res.claims)
    print(
        f"{len(res.claims)} claims over {res.design.samples} points ({res.design.method}, seed {res.design.seed}, "
        f"{len(res.design.assumptions)} assumptions): {robust} robust, {len(res.claims) - robust} fragile; "
        f"{res.points_computed} tasks computed, {res.points_from_cache} from {args.out}/points, "
        f"{res.wall_time_s:.1f} s on {res.scheduler} ({res.workers} workers)"
    )
    for c in res.claims:
        top = ", ".join(f"{s['assumption']} {s['index']:.2f}" for s in c.sensitivity[:3] if s["index"] > 0)
        why = f"most influential ({c.sensitivity_of}, {res.sensitivity_method}): {top}" if top else "no margin to rank"
        print(f"  {c.id:28} {c.summary()}; {why}")
    print(f"wrote {Path(args.out) / 'robustness.json'}")
    return EXIT_OK


def _cmd_audit(args: argparse.Namespace) -> int:
    from assc_verify.model.audit import audit_urdf, robot_urdf
    from assc_verify.report.build import to_jsonable

    path = Path(args.urdf) if args.urdf else robot_urdf(args.robot)
    res = audit_urdf(path, robot=args.robot)
    if args.json:
        print(json.dumps(to_jsonable(res.to_dict()), indent=2))
        return EXIT_OK
    print(f"{res.robot} ({res.path}): {len(res.links)} links, {res.n_inconsistent} inconsistent; parsers {res.parsers}")
    for link in res.links:
        pi = ", ".join(f"{v:.3g}" for v in link.principal_inertias)
        print(
            f"  {link.name:28s} m {link.mass:9.4g} kg  I ({pi})  min eig J {link.min_pseudo_inertia_eig:.2e}  "
            f"{link.verdict}"
        )
    if res.skew_max_abs is not None:
        print(
            f"dM/dt - 2C skew-symmetric (Pinocchio, random states): {res.skew_holds} "
            f"(max |N + N^T| {res.skew_max_abs:.1e})"
        )
    for note in res.notes:
        print(f"note: {note}")
    return EXIT_OK


def _cmd_validate_params(args: argparse.Namespace) -> int:
    from assc_verify.report.build import to_jsonable
    from assc_verify.robots.scorbot.validate import validate_params

    d = validate_params(samples=args.samples, seed=args.seed, workers=args.workers)
    if args.json:
        print(json.dumps(to_jsonable(d), indent=2))
        return EXIT_OK
    c = d["consistency"]
    print(
        f"regressor fit of eq. (18) to the URDF structure: residual {d['regressor_residual']:.2e} (relative); "
        f"{d['rank']} of {d['n_parameters']} parameters identifiable"
    )
    for name, value in d["base_parameters"].items():
        if abs(value) > 1e-12:
            print(f"  {name:16s} {value:.6g}")
    print(f"physical consistency: {c['outcome']} ({c['meaning']})")
    r = d["rotor_inertia_range"]
    for joint in ("base_yaw", "shoulder", "elbow"):
        j = r[joint]["max_rotor_kg_m2"]
        print(f"  largest rotor inertia the table allows, {joint}: {j:.3g} kg m^2 (gear {r['gear_ratio']:g}:1)")
    env = d["envelope"]
    mism = ", ".join(f"{m:+.1%}" for m in d["kappa_mismatch"])
    print(
        f"links inside the envelope (radius {env['radius']:g} m, {env['extension']:g} m behind each joint): "
        f"{'realisable' if d['envelope_feasible'] else 'not realisable'}; "
        f"closest table's mismatch per kappa1..7: {mism}"
    )
    s = d["smallest_envelope"]
    if s.get("scale") is not None:
        print(
            f"  smallest envelope that realises the table: {s['scale']:.3g} x (radius {s['envelope']['radius']:.3g} m)"
        )
    return EXIT_OK


def _cmd_make_urdf(args: argparse.Namespace) -> int:
    from assc_verify.robots.scorbot.urdf import default_urdf_path, scorbot_urdf_xml

    xml = scorbot_urdf_xml()
    if args.check:
        from assc_verify.files import read_user_text

        target = Path(args.out) if args.out else default_urdf_path()
        current = read_user_text(target, "--out")
        if current != xml:
            print(
                f"{target} differs from what the generator writes; regenerate with assc-verify make-urdf --out {target}"
            )
            return EXIT_FINDING
        print(f"{target} is up to date")
        return EXIT_OK
    if args.out is None:
        sys.stdout.write(xml)
        return EXIT_OK
    from assc_verify.files import write_user_text

    write_user_text(args.out, xml, "--out")
    print(f"wrote {args.out}")
    return EXIT_OK


def _cmd_experiment(args: argparse.Namespace) -> int:
    from assc_verify.control import make_controller
    from assc_verify.experiment.emulate import run_experiment
    from assc_verify.experiment.hardware import DigitalLoop, Effects, ExperimentSetup, Hardware

    ctrl = make_controller(args.controller)
    hw = Hardware(encoder_counts=args.counts, supply_voltage=args.supply)
    loop = DigitalLoop(period=args.period, delay=args.delay, velocity_filter_hz=args.velocity_filter,
                       torque_map=args.torque_map)  # fmt: skip
    off = [w.strip() for w in args.without.split(",") if w.strip()]
    effects = Effects().without(*off)
    setup = ExperimentSetup(duration=args.duration, warm_start=args.warm_start, seed=args.seed)
    if args.plot is not None:
        from assc_verify.files import prepare_out_dir

        plot_dir = prepare_out_dir(args.plot, option="plot")
    if not args.json:
        print(f"emulating {ctrl.name} for {args.duration:g} s at a {args.period:g} s period ...", file=sys.stderr)
    ex = run_experiment(ctrl, setup=setup, hardware=hw, loop=loop, effects=effects)
    s = ex.summary()
    if args.plot is not None:
        from assc_verify.experiment.hardware import PAPER_BOUNDS
        from assc_verify.report import figures

        tc = setup.convergence_time
        s["figures"] = [
            str(figures.experiment_errors(ex, plot_dir / "errors.png", f"emulated experiment: {ctrl.name}",
                                          PAPER_BOUNDS if ctrl.name == "assc" else None)),
            str(figures.experiment_duty({ctrl.name: ex}, plot_dir / "duty.png",
                                        (min(tc, args.duration), min(tc + 1.0, args.duration)))),
        ]  # fmt: skip
    if args.json:
        from assc_verify.report.build import to_jsonable

        print(json.dumps(to_jsonable(s), indent=2))
    else:

        def per_joint(x: list[float] | None, fmt: str = ".3g", unit: str = "") -> str:
            if x is None:
                return "n/a (no converged part: the run ends or diverges before the convergence time)"
            return ", ".join(format(v, fmt) for v in x) + unit

        print(
            f"{s['controller']} emulated: {s['duration_s']:g} s at a {s['period_s']:g} s period, warm start "
            f"{s['warm_start']}, torque map {s['torque_map']}, wall {s['wall_time_s']:.2f} s"
        )
        if s["diverged"]:
            print(f"DIVERGED at t = {s['diverged_at_s']:.4g} s")
        after = per_joint(s["max_error_after_convergence"], unit=" rad")
        print(f"  max |e_i| after {setup.convergence_time:g} s: {after}")
        print(f"  RMS e_i over the run: {per_joint(s['rms_error'], unit=' rad')}")
        print(f"  peak duty {per_joint(s['peak_duty'], '.2f')}; clipped {per_joint(s['saturated_fraction'], '.0%')}")
        print(f"  encoder step at the joint {s['quantisation_step_rad']:.3g} rad")
        for f in s.get("figures", []):
            print(f"  wrote {f}")
    return EXIT_FINDING if s["diverged"] else EXIT_OK


def _cmd_codegen(args: argparse.Namespace) -> int:
    from assc_verify.control import make_controller
    from assc_verify.embedded.check import check_codegen
    from assc_verify.files import prepare_out_dir

    ctrl = make_controller(args.controller)
    prepare_out_dir(args.out, option="out")  # a folder that cannot be written is refused before any work
    if not args.json:
        print(f"generating {args.precision}-precision C for {ctrl.name} and checking it ...", file=sys.stderr)
    res = check_codegen(ctrl, args.precision, args.out, target=not args.no_target)
    d = res.to_dict()
    if args.json:
        from assc_verify.report.build import to_jsonable

        print(json.dumps(to_jsonable(d), indent=2))
    else:
        print(f"{ctrl.name}, {args.precision} precision: wrote {', '.join(d['files'])}")
        errs = ", ".join(f"{k} {v:.1e}" for k, v in d["host_rel_error"].items())
        print(f"  host build against the library along {d['steps_checked']} steps: {errs}; "
              f"{'matches' if d['host_matches'] else 'DOES NOT MATCH'}")  # fmt: skip
        flips = d["rate_sign_flips"]
        if not d["host_matches"] and flips.get("steps"):
            w = ", ".join(f"{k} {v:.1e}" for k, v in flips["rel_error_without"].items())
            print(
                f"  why: at {flips['steps']} steps a joint rate in the paper's angles has another sign in single "
                f"precision ({flips['double_rate_exactly_zero']} of them exactly 0 in double: phi3 = q2 + q3 with "
                "the two motors moving by opposite counts), so the friction term kappa11..13 sgn(dphi) of eq. (18) "
                f"switches by 2 kappa; without those steps: {w} "
                f"({'within' if flips['explains_mismatch'] else 'still outside'} the tolerances)"
            )
        t = d["target"]
        if t:
            lo, hi = t["time_per_step_s"]
            print(f"  {t['machine']} (Cortex-M4F): {t['instructions_per_step']:.0f} instructions per step, "
                  f"{lo * 1e6:.3g} to {hi * 1e6:.3g} us at 168 MHz, {t['code_bytes']} B code, "
                  f"{t['stack_bytes']} B stack, outputs {'match' if t['matches_host'] else 'DO NOT MATCH'} "
                  "the host's")  # fmt: skip
        elif d["target_note"]:
            print(f"  {d['target_note']}")
    return EXIT_OK if res.matches else EXIT_FINDING


_COMMANDS = {
    "report": _cmd_report,
    "crosscheck": _cmd_crosscheck,
    "trajectory": _cmd_trajectory,
    "simulate": _cmd_simulate,
    "experiment": _cmd_experiment,
    "codegen": _cmd_codegen,
    "stability": _cmd_stability,
    "audit": _cmd_audit,
    "validate-params": _cmd_validate_params,
    "robustness": _cmd_robustness,
    "make-urdf": _cmd_make_urdf,
}


def _cli_option(parser: argparse.ArgumentParser, command: str, name: str) -> str:
    """The command-line spelling (``--log-interval``) of a library parameter name (``log_interval``)."""
    if name.startswith("-"):
        return name
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    dest = _ALIASES.get(name, name)
    for action in sub._actions:
        if action.dest == dest and action.option_strings:
            return action.option_strings[0]
    return name


_LINE_CHARS = 600
"""Longest error line [characters]; a library message quotes each value cut already (errors.shown), this
catches what argparse or a dependency quotes whole."""


def _cut(text: str) -> str:
    return text if len(text) <= _LINE_CHARS else f"{text[: _LINE_CHARS - 40]}... ({len(text):,} characters)"


def _one_line(text: object) -> str:
    return _cut(" ".join(str(text).split()))


_PATH_OPTIONS = ("out", "plot", "robustness", "urdf", "model", "scheduler")
"""Options that name a file, folder or address: an empty value is refused rather than read as the default."""


def _refuse_empty_paths(args: argparse.Namespace) -> None:
    for name in _PATH_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, str) and not value.strip():
            raise OptionError(f"--{name}", value, "is empty; give a path (or leave the option out for the default)")


def _stdout_to_devnull() -> None:
    """After a failed write, point fd 1 at /dev/null so that the interpreter's final flush stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - nothing more to do
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``assc-verify`` console script."""
    if sys.stderr is None:  # started with standard error closed (2>&-): print() would send its lines to stdout
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115 - for the life of the process
    if sys.stdout is None:  # started with standard output closed (>&-): every result would be lost
        print("assc-verify: error: standard output is closed; nothing could be printed", file=sys.stderr)
        return EXIT_OUTPUT
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # bad arguments (one line, exit 2) or --help (exit 0)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    command = args.command or "assc-verify"
    restore = _on_sigterm_raise()
    shown_warning = warnings.showwarning

    def one_line_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
        if issubclass(category, UserWarning) and category.__module__.startswith("assc_verify"):
            print(f"assc-verify {command}: warning: {_one_line(str(message))}", file=sys.stderr)
        else:
            shown_warning(message, category, *_, **__)

    warnings.showwarning = one_line_warning
    quiet = bool(getattr(args, "quiet", False))
    stop_listening = _announce_compilations() if not quiet else (lambda: None)
    try:
        code = _run(parser, args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        _stdout_to_devnull()
        return EXIT_PIPE
    except AsscError as exc:
        if isinstance(exc, OptionError):
            exc = exc.renamed(_cli_option(parser, command, exc.option))
        print(f"assc-verify {command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Terminated:
        print(f"assc-verify {command}: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print(f"assc-verify {command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:
        _stdout_to_devnull()
        print(f"assc-verify {command}: error: cannot write: {_one_line(exc)}", file=sys.stderr)
        return EXIT_OUTPUT
    except Exception as exc:  # noqa: BLE001 - one line instead of a traceback, which a debug switch shows
        if os.environ.get("ASSC_VERIFY_DEBUG"):
            raise
        print(
            f"assc-verify {command}: internal error: {exc.__class__.__name__}: {_one_line(exc)[:300]} "
            "(ASSC_VERIFY_DEBUG=1 shows the traceback; please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        restore()
        stop_listening()
        warnings.showwarning = shown_warning


def _announce_compilations() -> Callable[[], None]:
    """A line on stderr before each long compilation (a first use of a large closed loop), with its estimate."""
    from assc_verify.compiled import on_compile

    def say(name: str, size: int, seconds: float, folder: Path) -> None:
        if seconds >= 5.0:
            print(
                f"compiling {name} ({size / 1e6:.1f} MB of C, first use): about {seconds:.0f} s on a 2-core machine; "
                f"cached afterwards in {folder}",
                file=sys.stderr,
                flush=True,
            )

    return on_compile(say)


def _on_sigterm_raise() -> Callable[[], None]:
    """SIGTERM raises :class:`Terminated` in this process while a command runs, so that it cleans up as after
    Ctrl-C (workers stopped, staging folders removed); returns what restores the previous handler.

    A process forked meanwhile (a worker) inherits the handler; there it does what SIGTERM does by default.
    """
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    me = os.getpid()

    def handler(signum: int, frame: Any) -> None:
        if os.getpid() != me:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        raise Terminated()

    # The handler raises in whatever the main thread runs; inside a garbage-collector callback or a __del__
    # (a library's, Dask's among them) Python swallows the exception ("Exception ignored in ...") and the
    # command would run on.  Such a swallowed Terminated is delivered again 10 ms later, from a timer thread (a
    # signal raised from here would be handled here, and swallowed again), once the callback has returned.
    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        if isinstance(info.exc_value, Terminated):
            again = threading.Timer(0.01, os.kill, (me, signal.SIGTERM))
            again.daemon = True
            again.start()
            return
        previous_hook(info)

    previous = signal.signal(signal.SIGTERM, handler)
    sys.unraisablehook = unraisable

    def restore() -> None:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook

    return restore


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    if args.version:
        from assc_verify import __version__

        print(f"assc-verify {__version__}")
        return EXIT_OK
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    _refuse_empty_paths(args)
    return _COMMANDS[args.command](args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
