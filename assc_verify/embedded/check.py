"""The generated C checked end to end: against the library's law, in the closed loop, on the target.

:func:`check_codegen` is what ``assc-verify codegen`` runs for one controller and precision;
:func:`embedded_evidence` what the report's embedded rows read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify.control.laws import Controller
from assc_verify.embedded.host import HostStep, c_outputs, equivalence, recorded_inputs, run_with_step
from assc_verify.embedded.target import missing_tools, run_on_target
from assc_verify.errors import OptionError
from assc_verify.experiment.hardware import Hardware
from assc_verify.robot import Robot, require_robot

DOUBLE_RTOL = 1e-12
"""Double-precision C against the library's CasADi law: the same expression, so rounding only."""
SINGLE_RTOL = 1e-4
"""Single-precision C against the library (double): float rounding (6e-8) amplified by the law."""
TARGET_RTOL = 1e-5
"""Target against host, both single precision: newlib's and glibc's expf/sinf/atan2f/acosf differ
by an ulp or two, which the law carries to a few times 1e-7 of an output's scale; 1e-5 leaves room."""


def pwm_step(hardware: Hardware | None = None) -> float:
    """One PWM level of the duty (2^-bits): a float difference can move a rounding by one level."""
    return 2.0 ** -(hardware or Hardware()).pwm_bits


def compare_outputs(
    got: dict[str, np.ndarray], ref: dict[str, np.ndarray], rtol: float, duty_atol: float
) -> tuple[bool, dict[str, float]]:
    """Whether two output sequences agree: duty to ``duty_atol``, the rest to ``rtol`` of each output's scale.

    Returns (agree, output -> max difference in the output's own measure: absolute for duty,
    relative to the largest |ref| otherwise).
    """
    worst, ok = {}, True
    for k, r in ref.items():
        d = np.abs(np.asarray(got[k], dtype=float) - r)
        if k == "duty":
            worst[k] = float(d.max()) if d.size else 0.0
            ok &= worst[k] <= duty_atol + 1e-9
        else:
            scale = float(np.abs(r).max()) if r.size else 0.0
            worst[k] = float(d.max() / scale) if scale > 0 else float(d.max()) if d.size else 0.0
            ok &= worst[k] <= rtol
    return bool(ok), worst


@dataclass
class CodegenCheck:
    """What ``assc-verify codegen`` measured for one controller and precision."""

    controller: str
    precision: str
    files: list[str]
    host_rel_error: dict[str, float]
    host_matches: bool
    steps: int
    target: dict[str, Any] | None = None
    target_note: str = ""
    extras: dict[str, Any] = field(default_factory=dict)
    rate_sign_flips: dict[str, Any] = field(default_factory=dict)
    """Steps where a joint rate's sign differs between the C and the library (:func:`rate_sign_flips`), how
    many of them have a double-precision rate of exactly 0, the error over the other steps, and whether the
    flips alone explain a mismatch (the check passes without them)."""

    @property
    def host_max_rel_error(self) -> float:
        return max(v for k, v in self.host_rel_error.items() if k != "duty") if self.host_rel_error else 0.0

    @property
    def matches(self) -> bool:
        return self.host_matches and (self.target is None or bool(self.target["matches_host"]))

    def to_dict(self) -> dict[str, Any]:
        return {
            "controller": self.controller,
            "precision": self.precision,
            "files": self.files,
            "host_max_rel_error": self.host_max_rel_error,
            "host_rel_error": self.host_rel_error,
            "host_matches": self.host_matches,
            "steps_checked": self.steps,
            "target": self.target,
            "target_note": self.target_note,
            "rate_sign_flips": self.rate_sign_flips,
            "matches": self.matches,
        }


def check_codegen(
    controller: Controller,
    precision: str = "single",
    out: str | Path = "codegen",
    *,
    robot: Robot,
    experiment: Any = None,
    target: bool = True,
    target_steps: int = 51,
) -> CodegenCheck:
    """Generate, build on the host, compare with the library along an emulated run; on the target if possible.

    Args:
        robot: the robot whose control step the C is.
        experiment: the emulated experiment (:class:`~assc_verify.experiment.emulate.Experiment`) whose recorded
            inputs are replayed (default the experiment on ``robot``, 5001 steps); it must have run on ``robot``.
        target: also cross-compile and run under QEMU (single precision only; skipped with a note when
            the toolchain is missing).
        target_steps: recorded steps replayed on the target (spread over the run).
    """
    from assc_verify._check import integer, require_type
    from assc_verify.experiment.emulate import Experiment, run_experiment

    require_type("controller", controller, Controller, "a Controller (assc_verify.control.make_controller('assc'))")
    if precision not in ("single", "double"):
        raise OptionError("precision", precision, "must be 'single' or 'double'")
    target_steps = integer("target_steps", target_steps, 1, 100_000, "steps replayed on the emulated target")
    robot = require_robot(robot)
    if experiment is None:
        experiment = run_experiment(controller, robot=robot)
    require_type("experiment", experiment, Experiment, "an Experiment (assc_verify.experiment.run_experiment)")
    if experiment.robot.digest != robot.digest:
        raise OptionError("experiment", experiment.robot.name, f"ran on another robot than {robot.name}")
    eq, code, host = equivalence(controller, precision, experiment, out)
    duty_atol = 0.0 if precision == "double" else pwm_step(experiment.hardware)
    rtol = DOUBLE_RTOL if precision == "double" else SINGLE_RTOL
    ok = all(v <= (duty_atol + 1e-12 if k == "duty" else rtol) for k, v in eq.rel_error.items())
    res = CodegenCheck(controller.name, precision, [str(p) for p in code.files], eq.rel_error, ok, eq.steps)
    res.rate_sign_flips = dict(eq.sign_flips)
    res.rate_sign_flips["explains_mismatch"] = bool(
        not ok
        and eq.sign_flips.get("steps", 0) > 0
        and all(
            v <= (duty_atol + 1e-12 if k == "duty" else rtol) for k, v in eq.sign_flips["rel_error_without"].items()
        )
    )
    if target and precision == "single":
        missing = missing_tools()
        if missing:
            res.target_note = (
                f"target check skipped: {', '.join(missing)} not installed (scripts/embedded-check --install)"
            )
        else:
            steps = recorded_inputs(controller, experiment)
            pick = steps[:: max(1, len(steps) // max(target_steps - 1, 1))][:target_steps]
            tr = run_on_target(code, pick, Path(out) / "target")
            host_out = c_outputs(host, pick)
            agree, worst = compare_outputs(tr.outputs, host_out, TARGET_RTOL, pwm_step(experiment.hardware))
            res.target = {
                "machine": tr.machine,
                "instructions_per_step": tr.instructions_per_step,
                "instructions_range": list(tr.instructions_range),
                "div_sqrt_per_step": tr.div_sqrt_per_step,
                "libm_instructions_per_step": tr.libm_per_step,
                "code_bytes": tr.code_bytes,
                "program_text_bytes": tr.elf_text_bytes,
                "stack_bytes": tr.stack_bytes,
                "stack_usage_static": tr.stack_usage_static,
                "time_per_step_s": list(tr.time_per_step_s),
                "share_of_10ms": list(tr.share_of(0.01)),
                "share_of_0.45ms": list(tr.share_of(4.5e-4)),
                "max_rate_hz": 1.0 / tr.time_per_step_s[1],
                "steps": tr.steps,
                "matches_host": agree,
                "target_vs_host": worst,
            }
    return res


def _exp_numbers(run: Any, convergence_time: float = 10.0) -> dict[str, Any]:
    """Per-joint max error after convergence and the norm statistics the experiment's rules read."""
    from assc_verify.experiment.emulate import measure_run, norm_stats
    from assc_verify.experiment.hardware import Effects, ExperimentSetup

    n = norm_stats(run, convergence_time)
    setup = ExperimentSetup(convergence_time=convergence_time)
    per_joint = measure_run(run, setup, Effects())["max_error_after_convergence"]
    return {"max_after": per_joint, "rms": n["rms"], "max_norm_after": n["max_after"]}


def single_precision_loop(
    out: str | Path, controllers: tuple[str, ...] = ("assc", "asc"), *, robot: Robot
) -> dict[str, Any]:
    """The experiment on ``robot`` rerun with the generated C in the loop, double and single: the numbers its claims
    read (``numbers``: ``<law>_<precision>`` -> max error after convergence per joint, RMS and max ||e||); whether
    the verdicts move is judged by the claims layer (:func:`assc_verify.claims.embedded.loop_verdicts`)."""
    from assc_verify.control import make_controller
    from assc_verify.embedded.codegen import generate_c
    from assc_verify.experiment.emulate import warm_start_weights

    nums: dict[str, dict[str, Any]] = {}
    for name in controllers:
        c = make_controller(name)
        W0 = warm_start_weights(c, robot=robot)
        for prec in ("double", "single"):
            step = HostStep(generate_c(c, prec, Path(out) / f"{name}_{prec}", robot=robot))
            nums[f"{name}_{prec}"] = _exp_numbers(run_with_step(c, step, W0=W0, robot=robot))
    return {"numbers": nums}


def embedded_evidence(out: str | Path, *, target: bool = True, robot: Robot) -> dict[str, Any]:
    """What the report's embedded rows read on ``robot``: the checks of ASSC's and ASC's C, and the float loop."""
    from assc_verify.control import make_controller
    from assc_verify.experiment.analysis import largest_stable_period
    from assc_verify.experiment.emulate import run_experiment
    from assc_verify.experiment.hardware import Effects

    checks = {}
    for name in ("assc", "asc"):
        c = make_controller(name)
        ex = run_experiment(c, robot=robot)  # one emulated run replayed through both precisions
        for prec in ("double", "single"):
            checks[f"{name}_{prec}"] = check_codegen(
                c, prec, Path(out) / f"{name}_{prec}", robot=robot, experiment=ex, target=target and prec == "single"
            ).to_dict()
    loop = single_precision_loop(Path(out) / "loop", robot=robot)
    assc = make_controller("assc")
    return {
        "checks": checks,
        "loop": loop,
        "period": 0.01,
        "stable_period_motors": largest_stable_period(assc, robot=robot),
        "stable_period_ideal": largest_stable_period(assc, effects=Effects(ideal=True), robot=robot),
    }
