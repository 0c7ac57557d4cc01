"""The command line's arguments: the parser of every command, its argument types, and the command-line
spelling of a library parameter's name (for error messages)."""

from __future__ import annotations

import argparse
from typing import NoReturn

from assc_verify.cli.exits import EXIT_BAD_INPUT
from assc_verify.cli.format import cut
from assc_verify.errors import OptionError

ALIASES = {
    "control_period": "sample_time",
    "load_time": "load_change",
    "load_factor": "load_change",
    "encoder_counts": "counts",
    "supply_voltage": "supply",
    "velocity_filter_hz": "velocity_filter",
    "effect": "without",
}
"""Library parameter names whose command-line option has another name."""


class Parser(argparse.ArgumentParser):
    """argparse that reports bad arguments in one line (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {cut(message)} (see {self.prog} --help)\n")


def nonneg_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid integer {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def positive_int(text: str) -> int:
    value = nonneg_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def nonneg_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number {text!r}") from None
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def section_list(text: str) -> tuple[str, ...]:
    """``model,experiment``: report sections by name (checked against the report's sections by ReportOptions)."""
    names = tuple(k.strip() for k in text.split(","))
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r}: an empty section name")
    return names


def urdf_arg(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path is not a URDF file")
    return text


def add_part_option(parser: argparse.ArgumentParser) -> None:
    """``--part FILE.py:NAME``: a part of the user's own claims, registered before the command runs."""
    parser.add_argument(
        "--part",
        action="append",
        default=[],
        metavar="FILE.py:NAME",
        help="a part of your own claims (an assc_verify.claims.Part in a Python file; repeatable), registered "
        "before the command runs",
    )


ROBOT_HELP = (
    "the robot: a robot plug-in's name (assc-verify robots lists them), an example-robot-data name (ur5, panda, ...) "
    "or a URDF file (default: scorbot, the paper's Scorbot-ER)"
)


def add_robot_option(parser: argparse.ArgumentParser, more: str = "") -> None:
    """``--robot NAME|URDF``: the robot the command runs on, resolved at the edge
    (:func:`assc_verify.plugins.resolve`)."""
    parser.add_argument("--robot", default=None, help=ROBOT_HELP + more)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="assc-verify", description="Check the ASSC Scorbot-ER paper model by model and claim by claim.")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=Parser)

    r = sub.add_parser("report", help="write the verification report (Markdown, figures, results.json)")
    r.add_argument(
        "--out",
        default=None,
        help="output folder (default: report/; with --robot, one folder per robot in report_beyond/); built beside it "
        "and moved into "
        "place when complete, replacing an older report",
    )
    r.add_argument(
        "--robot",
        action="append",
        default=None,
        help="instead of the paper's robot, 'beyond the paper': the paper's checks that apply to another robot "
        "(example-robot-data name or URDF file; repeat for several, e.g. --robot ur5 --robot panda)",
    )
    r.add_argument(
        "--duration", type=positive_float, default=50.0, help="with --robot: simulated time [s] (default 50)"
    )
    r.add_argument(
        "--skip",
        type=section_list,
        default=(),
        help="comma-separated sections to leave out (model, parameters, trajectory, simulation, stability, "
        "experiment, embedded); their claims are not judged",
    )
    r.add_argument("--samples", type=positive_int, default=2000, help="cross-check samples (default 2000)")
    r.add_argument("--seed", type=nonneg_int, default=0, help="random seed (default 0)")
    r.add_argument("--urdf", type=urdf_arg, default=None, help="URDF to check (default: the library's Scorbot-ER)")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    r.add_argument(
        "--fresh",
        action="store_true",
        help="compute every job again instead of reusing the results stored by an earlier report of the same "
        "inputs and code (stored in the cache folder, results/; $ASSC_VERIFY_RESULTS moves it)",
    )
    r.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="processes the report's jobs run in (default: the machine's cores, at most 2; 1: one after another)",
    )
    r.add_argument(
        "--robustness",
        default=None,
        help="folder of an 'assc-verify robustness --out DIR' sweep, for the claims table's robustness column",
    )
    r.add_argument(
        "--findings",
        default=None,
        metavar="FILE",
        help="also write the report's findings.md (prose generated from its results) to FILE, e.g. docs/findings.md, "
        "and the data it is rendered from beside it (FILE with the suffix .json)",
    )
    add_part_option(r)

    c = sub.add_parser("crosscheck", help="compare eq. (18) with a URDF through Pinocchio")
    c.add_argument("--urdf", type=urdf_arg, default=None, help="URDF file (default: the library's Scorbot-ER)")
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
    c.add_argument("--samples", type=positive_int, default=1000, help="random samples (default 1000)")
    c.add_argument("--seed", type=nonneg_int, default=0, help="random seed (default 0)")
    c.add_argument("--json", action="store_true", help="print one JSON object")

    t = sub.add_parser("trajectory", help="joint references of the paper's circle, eq. (19), by CasADi IK")
    t.add_argument("--rate", type=positive_float, default=100.0, help="samples per second [Hz] (default 100)")
    t.add_argument("--duration", type=positive_float, default=50.0, help="duration [s] (default 50)")
    t.add_argument("--elbow", choices=("up", "down"), default="up", help="elbow branch (default up)")
    t.add_argument(
        "--out",
        default=None,
        help="CSV file: t, phi1..3, dphi1..3, ddphi1..3 (paper angles); an existing file is overwritten",
    )
    add_robot_option(t, "; its task (the paper's circle on the paper's robot, else a circle about its tool)")
    t.add_argument("--json", action="store_true", help="print one JSON object")

    m = sub.add_parser("simulate", help="closed-loop run of a controller on the paper's scenario")
    m.add_argument(
        "--controller",
        required=True,
        help="assc, asc, ctc, pdg or smc, or your own law as FILE.py:NAME (a Controller subclass or a function "
        "law(ops, phi, dphi, ref, model) -> tau)",
    )
    m.add_argument("--duration", type=positive_float, default=50.0, help="simulated time [s] (default 50)")
    m.add_argument("--step", type=positive_float, default=2e-4, help="RK4 step [s] (default 2e-4)")
    m.add_argument(
        "--sample-time",
        type=positive_float,
        default=None,
        help="sampled-data control period [s], zero-order hold (a multiple of --step); default continuous",
    )
    m.add_argument("--log-interval", type=positive_float, default=0.01, help="logging interval [s] (default 0.01)")
    m.add_argument("--disturbance", choices=("uniform", "sine", "none"), default="uniform")
    m.add_argument("--seed", type=nonneg_int, default=0)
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
    add_robot_option(m, "; a robot without a task of its own follows a 0.05 m, 50 s circle about its tool")
    m.add_argument("--urdf", type=urdf_arg, default=None, help="another robot from a URDF file (like --robot)")
    m.add_argument("--torque-limit", type=positive_float, default=None, help="actuator limit |tau_i| [N m]")
    m.add_argument(
        "--quantization",
        type=positive_float,
        default=None,
        help="encoder resolution on phi [rad] (reference engine); default exact",
    )
    m.add_argument("--plot", default=None, help="folder for the run's figures")
    m.add_argument("--json", action="store_true", help="print one JSON object")

    b = sub.add_parser("stability", help="UUB constants, Lyapunov searches, derivation steps, sampled-data limit")
    b.add_argument("--examples", type=positive_int, default=300, help="hypothesis examples per search (default 300)")
    b.add_argument("--seed", type=nonneg_int, default=0)
    b.add_argument("--skip-sampled", action="store_true", help="skip the sampled-data study (about a minute)")
    b.add_argument("--e-max", type=positive_float, default=0.02, help="operating domain: |e_i| bound [rad]")
    b.add_argument("--de-max", type=positive_float, default=0.2, help="operating domain: |de_i| bound [rad/s]")
    add_robot_option(
        b, "; the same analysis on its own closed loop, n-joint ASSC with the paper's gains along its task "
        "(--certify: the paper's robot only)"
    )  # fmt: skip
    b.add_argument(
        "--controller",
        default=None,
        help="with --lyapunov: the law (a built-in name or FILE.py:NAME) whose closed loop the candidate is tried on",
    )
    b.add_argument(
        "--lyapunov",
        default=None,
        help="your own Lyapunov candidate FILE.py:V, V(ops, t, phi, dphi, W, ref, model): search for dV/dt > 0",
    )
    b.add_argument(
        "--setpoint", default=None, help="with --lyapunov: regulate to these joint angles [rad], comma-separated"
    )
    b.add_argument(
        "--rate", type=positive_float, default=None, help="with --lyapunov: |dphi_i| bound [rad/s] (default 2)"
    )
    b.add_argument(
        "--outside-error", type=nonneg_float, default=None, help="with --lyapunov: only states with ||e|| >= this [rad]"
    )
    b.add_argument(
        "--outside-rate",
        type=nonneg_float,
        default=None,
        help="with --lyapunov: only states with ||dphi_d - dphi|| >= this [rad/s]",
    )
    b.add_argument(
        "--outside-signal",
        default=None,
        help="with --lyapunov: NAME:R, only states where the law's signal NAME (e.g. s) has a norm >= R",
    )
    b.add_argument(
        "--plot",
        default=None,
        help="with --lyapunov: folder for candidate_dVdt.png, dV/dt over a plane of two joints' rates at the "
        "counterexample (or at the certificate's largest value, or at rest)",
    )
    b.add_argument(
        "--angles",
        default=None,
        help="with --lyapunov: the joint angles' box [rad], LO:HI per joint, comma-separated (one value fixes "
        "that angle); default the robot's joint limits",
    )
    b.add_argument(
        "--certify",
        action="store_true",
        help="also certify (interval branch and bound): the paper's eps_m, corrected bound and a box of "
        "counterexamples; with --lyapunov, the sign of sup dV/dt over the region (exit 0 only when dV/dt < 0 "
        "is certified)",
    )
    b.add_argument(
        "--boxes",
        type=positive_int,
        default=None,
        help="with --certify: the box budget (default 8000: ~45 s for eps_m, ~5 s for a two-link candidate)",
    )
    b.add_argument("--json", action="store_true", help="print one JSON object")

    w = sub.add_parser(
        "robustness", help="re-judge the claims over the assumed values' plausible ranges (Dask, resumable)"
    )
    w.add_argument(
        "--claims", default="*", help="comma-separated patterns on claim ids, e.g. 'sim.*,stab.beta' (default all)"
    )
    w.add_argument("--samples", type=positive_int, default=64, help="design points (default 64)")
    w.add_argument("--seed", type=nonneg_int, default=0, help="seed of the design and of the disturbances")
    w.add_argument("--method", choices=("sobol", "lhs"), default="sobol", help="space-filling design (default sobol)")
    where = w.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=positive_int,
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
    w.add_argument(
        "--flips",
        action="store_true",
        help="for each fragile claim, search from the defaults for where each assumption it reads flips its verdict "
        "(bisection on its own simulations; minutes)",
    )
    add_part_option(w)
    w.add_argument("--list", action="store_true", help="list the assumptions and their ranges, and exit")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.add_argument("--json", action="store_true", help="print one JSON object")

    k = sub.add_parser("claims", help="list every claim: its part, where in the paper, what it reads, whether swept")
    k.add_argument("--claims", default="*", help="comma-separated patterns on claim ids (default all)")
    add_part_option(k)
    k.add_argument("--json", action="store_true", help="print one JSON list")

    o = sub.add_parser("robots", help="list the robot plug-ins installed (assc_verify.robots entry points)")
    o.add_argument("--json", action="store_true", help="print one JSON object")

    x = sub.add_parser(
        "experiment", help="the experiment of Sec. 3.2 emulated: geared DC motors, H-bridge, encoders, digital loop"
    )
    x.add_argument("--controller", default="assc", help="assc, asc, ctc, pdg or smc (default assc)")
    add_robot_option(x, "; one of the rig's motors on each joint")
    x.add_argument("--period", type=positive_float, default=0.01, help="control period [s] (default 0.01)")
    x.add_argument("--duration", type=positive_float, default=50.0, help="emulated time [s] (default 50)")
    x.add_argument(
        "--counts", type=positive_float, default=80.0, help="encoder counts per motor revolution after quadrature"
    )
    x.add_argument("--supply", type=positive_float, default=12.0, help="H-bridge supply [V] (default 12)")
    x.add_argument("--delay", action="store_true", help="apply each command one period late")
    x.add_argument("--velocity-filter", type=positive_float, default=None, help="low-pass cut-off on the velocity [Hz]")
    x.add_argument("--warm-start", choices=("sim", "zero"), default="sim", help="initial weights (default sim)")
    x.add_argument("--torque-map", choices=("model", "linear"), default="model", help="torque to voltage")
    x.add_argument(
        "--without",
        default="",
        help="comma-separated actuator effects to switch off: back_emf, rotor_inertia, inductance, saturation, "
        "encoder, pwm, gear_losses",
    )
    x.add_argument("--seed", type=nonneg_int, default=0, help="seed of the simulation whose weights start the run")
    x.add_argument("--plot", default=None, help="folder for the run's figures")
    x.add_argument("--json", action="store_true", help="print one JSON object")

    g = sub.add_parser("codegen", help="the control step as C (CasADi), checked on the host and on a Cortex-M4F")
    g.add_argument("--controller", default="assc", help="assc, asc, ctc, pdg or smc (default assc)")
    add_robot_option(g, "; its model's parameters and its reference's numbers are the step's inputs")
    g.add_argument("--precision", choices=("single", "double"), default="single", help="C float type (default single)")
    g.add_argument("--out", default="codegen", help="folder for the C files (default codegen/)")
    g.add_argument("--no-target", action="store_true", help="skip the Cortex-M4F build and QEMU run")
    g.add_argument("--json", action="store_true", help="print one JSON object")

    a = sub.add_parser("audit", help="inertia audit of any URDF (or an example-robot-data robot)")
    src = a.add_mutually_exclusive_group(required=True)
    src.add_argument("--urdf", type=urdf_arg, help="URDF file")
    src.add_argument(
        "--robot",
        help="example-robot-data robot, by file stem (e.g. ur5_robot, talos_full_v2), or package/stem where "
        "two files share a stem (e.g. anymal_b_simple_description/anymal)",
    )
    a.add_argument("--json", action="store_true", help="print one JSON object")

    v = sub.add_parser("validate-params", help="the paper's kappas: rigid-body fit, identifiability, consistency")
    v.add_argument("--samples", type=positive_int, default=200, help="regressor samples (default 200)")
    v.add_argument("--seed", type=nonneg_int, default=0)
    v.add_argument(
        "--workers",
        type=positive_int,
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


def cli_option(parser: argparse.ArgumentParser, command: str, name: str) -> str:
    """The command-line spelling (``--log-interval``) of a library parameter name (``log_interval``)."""
    if name.startswith("-"):
        return name
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    dest = ALIASES.get(name, name)
    for action in sub._actions:
        if action.dest == dest and action.option_strings:
            return action.option_strings[0]
    return name


PATH_OPTIONS = ("out", "plot", "robustness", "urdf", "model", "scheduler", "part", "findings")
"""Options that name a file, folder or address: an empty value is refused rather than read as the default."""


def refuse_empty_paths(args: argparse.Namespace) -> None:
    for name in PATH_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, str) and not value.strip():
            raise OptionError(f"--{name}", value, "is empty; give a path (or leave the option out for the default)")
