"""The generated C of the control step: on the host against the library, in the loop, on a Cortex-M4F.

Independent computations that must agree, with their tolerances:

* the double-precision C (compiled by the system compiler, called through ctypes) and the library's
  CasADi law along an emulated run: 1e-12 relative per output (both evaluate one expression);
* the single-precision C and the same law: 1e-4 relative, the duty within one PWM level;
* the emulated experiment with the double C in a Python loop and the compiled emulation: equal to
  1e-12 rad (the same plant, encoder and law);
* the Cortex-M4F build under QEMU and the host's single-precision build: 1e-5 of each output's scale
  (newlib's and glibc's float maths differ by an ulp or two), the duty within one PWM level.
"""

from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from assc_verify.claims import embedded
from assc_verify.claims.core import CONFIRMED, NOT_CHECKABLE, REFUTED
from assc_verify.claims.embedded import EmbeddedEvidence
from assc_verify.cli import main
from assc_verify.control import make_controller
from assc_verify.embedded.check import (
    DOUBLE_RTOL,
    SINGLE_RTOL,
    TARGET_RTOL,
    check_codegen,
    compare_outputs,
    pwm_step,
)
from assc_verify.embedded.codegen import generate_c
from assc_verify.embedded.host import (
    HostStep,
    c_outputs,
    equivalence,
    recorded_inputs,
    reference_outputs,
    relative_errors,
    run_with_step,
)
from assc_verify.embedded.target import missing_tools, run_on_target
from assc_verify.errors import OptionError
from assc_verify.experiment.emulate import run_experiment, warm_start_weights
from assc_verify.experiment.hardware import ExperimentSetup
from assc_verify.report.sentences import render
from assc_verify.robots.scorbot.robot import scorbot

ASSC = make_controller("assc")


@pytest.fixture(scope="module")
def experiment():
    return run_experiment(ASSC, setup=ExperimentSetup(duration=3.0), robot=scorbot())


@pytest.fixture(scope="module")
def steps(experiment):
    return recorded_inputs(ASSC, experiment)


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    return generate_c(ASSC, "single", tmp_path_factory.mktemp("single"), robot=scorbot())


@pytest.mark.parametrize("name", ["assc", "asc"])
def test_double_precision_c_equals_the_library(name: str, tmp_path) -> None:
    ctrl = make_controller(name)
    ex = run_experiment(ctrl, setup=ExperimentSetup(duration=3.0), robot=scorbot())
    code = generate_c(ctrl, "double", tmp_path, robot=scorbot())
    st = recorded_inputs(ctrl, ex)
    err = relative_errors(c_outputs(HostStep(code), st), reference_outputs(code, st))
    assert max(err.values()) <= DOUBLE_RTOL, err


def test_single_precision_deviation_is_measured_and_small(single, steps) -> None:
    got, ref = c_outputs(HostStep(single), steps), reference_outputs(single, steps)
    ok, worst = compare_outputs(got, ref, SINGLE_RTOL, pwm_step())
    assert ok, worst
    assert 0 < worst["tau"] < SINGLE_RTOL  # float rounding shows, but small


def test_a_swapped_weight_index_is_caught(tmp_path, steps) -> None:
    code = generate_c(ASSC, "single", tmp_path, robot=scorbot())
    src = code.files[0].read_text()
    a = re.search(r"arg\[4\]\? arg\[4\]\[3\] : 0", src)
    b = re.search(r"arg\[4\]\? arg\[4\]\[4\] : 0", src)
    assert a and b
    swapped = src.replace("arg[4][3]", "@@").replace("arg[4][4]", "arg[4][3]").replace("@@", "arg[4][4]")
    code.files[0].write_text(swapped)
    got, ref = c_outputs(HostStep(code), steps), reference_outputs(code, steps)
    ok, worst = compare_outputs(got, ref, SINGLE_RTOL, pwm_step())
    assert not ok and worst["W_next"] > 1e-3


def test_single_precision_code_has_no_double_arithmetic(single) -> None:
    src = single.files[0]
    proc = subprocess.run(
        ["cc", "-O2", "-Wdouble-promotion", "-Werror", "-c", str(src), "-o", "/dev/null"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[:500]
    assert "expf(" in src.read_text() and re.search(r"\bexp\(", src.read_text()) is None


def test_the_wrapper_names_every_argument_with_its_meaning(single) -> None:
    header = single.files[3].read_text()
    for name in ("q", "q_prev", "v_prev", "t", "W", "period", "gains", "model", "reference", "drive",
                 "duty", "tau", "W_next", "v"):  # fmt: skip
        assert re.search(rf"\*   {name}\s+\(\s*\d+\)", header), name
    assert "malloc" not in "".join(p.read_text() for p in single.files)


def test_the_double_c_in_a_python_loop_reproduces_the_compiled_emulation(tmp_path) -> None:
    W0 = warm_start_weights(ASSC, robot=scorbot())
    ref = run_experiment(ASSC, setup=ExperimentSetup(duration=3.0), robot=scorbot()).run
    got = run_with_step(
        ASSC, HostStep(generate_c(ASSC, "double", tmp_path, robot=scorbot())), duration=3.0, W0=W0, robot=scorbot()
    )
    assert np.abs(got.phi - ref.phi).max() <= 1e-12
    assert np.abs(got.signals["duty"] - ref.signals["duty"]).max() <= 1e-12
    # one result type: the same fields, the reference and the law's torque among them
    assert got.engine == ref.engine == "experiment" and np.array_equal(got.t, ref.t)
    for k in ("phid", "dphid", "ddphid", "tau"):
        assert np.abs(getattr(got, k) - getattr(ref, k)).max() <= 1e-12, k
    assert np.array_equal(got.signals["counts"], ref.signals["counts"])


def test_output_comparison_objects_to_a_difference() -> None:
    ref = {"duty": np.array([[0.5, -0.25]]), "tau": np.array([[1.0, 2.0]]), "W_next": np.ones((1, 2)),
           "v": np.ones((1, 2))}  # fmt: skip
    assert compare_outputs(ref, ref, TARGET_RTOL, 2**-12)[0]
    off = dict(ref, tau=ref["tau"] * (1 + 1e-4))
    assert not compare_outputs(off, ref, TARGET_RTOL, 2**-12)[0]
    duty = dict(ref, duty=ref["duty"] + 2 * 2**-12)
    assert not compare_outputs(duty, ref, TARGET_RTOL, 2**-12)[0]


def test_bad_precision_is_refused(tmp_path) -> None:
    with pytest.raises(OptionError, match="precision"):
        generate_c(ASSC, "half", tmp_path, robot=scorbot())
    (tmp_path / "file").write_text("")
    with pytest.raises(OptionError, match="out"):
        generate_c(ASSC, "single", tmp_path / "file", robot=scorbot())


def test_cli_codegen(tmp_path, capsys) -> None:
    assert main(["codegen", "--precision", "double", "--out", str(tmp_path), "--no-target", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["controller"] == "assc" and d["precision"] == "double" and d["host_max_rel_error"] <= DOUBLE_RTOL
    assert all((tmp_path / p.split("/")[-1]).is_file() for p in d["files"]) and len(d["files"]) == 4
    assert main(["codegen", "--precision", "quad"]) == 2
    assert main(["codegen", "--controller", "pid", "--out", str(tmp_path)]) == 2


# ----------------------------------------------------------------------------- claims
def embedded_claims(ev: dict):
    """The rows of the embedded claims: their rules (claims.embedded) and sentences (report.sentences)."""
    return render(embedded.PART, EmbeddedEvidence(**ev))


def _ev(time_hi: float = 4e-5, same: bool = True, target: bool = True) -> dict:
    t = {"machine": "netduinoplus2", "instructions_per_step": 3000.0, "div_sqrt_per_step": 60.0,
         "libm_instructions_per_step": 1000.0, "time_per_step_s": [2e-5, time_hi], "code_bytes": 20000,
         "stack_bytes": 500, "matches_host": True}  # fmt: skip
    check = {"host_rel_error": {"duty": 2.4e-4, "tau": 2e-6, "W_next": 1e-7, "v": 4e-6},
             "target": t if target else None, "target_note": "" if target else "tools missing"}  # fmt: skip
    nums = {"max_after": [0.01, 0.02, 0.02]}
    v = {"exp.error_bounds": False, "exp.assc_tracks_better": False}
    return {
        "period": 0.01,
        "stable_period_motors": 1.2e-3,
        "stable_period_ideal": 4.8e-4,
        "checks": {"assc_single": check, "asc_single": check, "assc_double": dict(check, target=None)},
        "loop": {"numbers": {"assc_single": nums, "assc_double": nums},
                 "verdicts": {"double": v, "single": v if same else dict(v, **{"exp.error_bounds": True})},
                 "same_verdicts": same},
    }  # fmt: skip


def test_embedded_claim_rules() -> None:
    ok = {c.id: c.verdict for c in embedded_claims(_ev())}
    assert ok == {"emb.stm32_budget": CONFIRMED, "emb.single_precision": CONFIRMED}
    slow = {c.id: c.verdict for c in embedded_claims(_ev(time_hi=0.02, same=False))}
    assert slow == {"emb.stm32_budget": REFUTED, "emb.single_precision": REFUTED}
    none = {c.id: c.verdict for c in embedded_claims(_ev(target=False))}
    assert none["emb.stm32_budget"] == NOT_CHECKABLE


# ----------------------------------------------------------------------------- on the target
needs_tools = pytest.mark.skipif(
    bool(missing_tools()), reason=f"needs {', '.join(missing_tools())} (scripts/embedded-check --install)"
)


@pytest.mark.embedded
@needs_tools
def test_target_outputs_match_the_host_and_the_step_is_counted(single, steps, tmp_path) -> None:
    pick = steps[::30]
    tr = run_on_target(single, pick, tmp_path, counted_steps=3)
    ok, worst = compare_outputs(tr.outputs, c_outputs(HostStep(single), pick), TARGET_RTOL, pwm_step())
    assert ok, worst
    assert 1000 < tr.instructions_per_step < 100_000 and tr.div_sqrt_per_step > 0 and tr.libm_per_step > 0
    assert 0 < tr.stack_bytes < 6144 and tr.code_bytes > 1000
    lo, hi = tr.time_per_step_s
    assert hi == pytest.approx(2 * lo, rel=0.2) and hi < 0.01


@pytest.mark.embedded
@needs_tools
def test_target_check_fails_when_the_target_computes_something_else(single, steps, tmp_path) -> None:
    """Target built from a perturbed copy of the code (a gain read from the wrong slot): it no longer matches."""
    import dataclasses
    import shutil

    folder = tmp_path / "code"
    shutil.copytree(single.files[0].parent, folder)
    bad = dataclasses.replace(single, files=[folder / p.name for p in single.files])
    src = bad.files[0].read_text()
    bad.files[0].write_text(src.replace("arg[6][2]", "arg[6][3]"))
    pick = steps[::60]
    tr = run_on_target(bad, pick, tmp_path / "run", counted_steps=1)
    ok, _ = compare_outputs(tr.outputs, c_outputs(HostStep(single), pick), TARGET_RTOL, pwm_step())
    assert not ok


def test_check_codegen_reports_the_missing_toolchain_or_the_target(tmp_path, experiment) -> None:
    res = check_codegen(ASSC, "single", tmp_path, experiment=experiment, target_steps=3, robot=scorbot())
    if missing_tools():
        assert res.target is None and "scripts/embedded-check" in res.target_note
    else:
        assert res.target["matches_host"] and res.matches


def test_a_kept_input_buffer_follows_its_object(single, steps) -> None:
    """HostStep keeps the converted buffer of a read-only input it saw at the previous call; a writable
    array is converted at every call, so changing it in place changes the output.  Two computations that
    must agree exactly: the step with kept buffers and a fresh HostStep that converts everything."""
    s = dict(steps[5])
    frozen = {k: v for k, v in s.items()}
    for k in ("gains", "model", "reference", "drive"):
        arr = np.array(s[k], dtype=float)
        arr.setflags(write=False)
        frozen[k] = arr
    kept = HostStep(single)
    kept(**frozen)
    again = kept(**frozen)  # the read-only inputs come from the kept buffers now
    fresh = HostStep(single)(**{k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in frozen.items()})
    for n in again:
        np.testing.assert_array_equal(again[n], fresh[n])
    writable = {k: (np.array(v, dtype=float) if isinstance(v, np.ndarray) else v) for k, v in frozen.items()}
    first = kept(**writable)
    writable["gains"][0] *= 2.0  # in place: must be seen
    second = kept(**writable)
    assert any(not np.array_equal(first[n], second[n]) for n in first)


def test_the_loop_verdicts_are_the_experiment_claims_rules() -> None:
    """The single-precision loop is judged by the experiment's own rules: the same numbers give the same
    verdicts in both precisions; a single-precision error past the paper's bound changes one."""
    from assc_verify.claims.embedded import loop_verdicts

    a = {"max_after": [1e-3, 1e-3, 1e-2], "rms": 0.01, "max_norm_after": 0.01}
    b = {"max_after": [1e-2, 1e-2, 1e-1], "rms": 0.05, "max_norm_after": 0.1}
    same = loop_verdicts({"numbers": {"assc_double": a, "assc_single": a, "asc_double": b, "asc_single": b}})
    assert same["same_verdicts"] and same["verdicts"]["double"] == {
        "exp.error_bounds": True,
        "exp.assc_tracks_better": True,
    }
    worse = dict(a, max_after=[1e-3, 1e-3, 0.05])
    moved = loop_verdicts({"numbers": {"assc_double": a, "assc_single": worse, "asc_double": b, "asc_single": b}})
    assert not moved["same_verdicts"] and moved["verdicts"]["single"]["exp.error_bounds"] is False


def test_the_generated_c_of_another_robot_reproduces_its_emulation(tmp_path) -> None:
    """The step generated for the UR5 (six joints, its rigid-body model's 60 parameters and its Fourier
    reference as inputs) against the compiled experiment on the UR5: the double-precision C in the Python loop
    and the compiled loop agree to 1e-12 in phi and duty, and the C against the library's CasADi step along the
    recorded inputs to 1e-12 in every output."""
    from assc_verify.robot import load_robot

    ur5 = load_robot("ur5")
    pdg = make_controller("pdg")
    ex = run_experiment(pdg, setup=ExperimentSetup(duration=0.5), robot=ur5)
    code = generate_c(pdg, "double", tmp_path, robot=ur5)
    assert code.sizes["q"] == code.sizes["duty"] == 6 and code.sizes["model"] == ur5.dynamics.nominal.size
    got = run_with_step(pdg, HostStep(code), duration=0.5, robot=ur5)
    assert np.abs(got.phi - ex.run.phi).max() <= 1e-12
    assert np.abs(got.signals["duty"] - ex.run.signals["duty"]).max() <= 1e-12
    eq, _, _ = equivalence(pdg, "double", ex, tmp_path)
    assert eq.steps == ex.run.t.size and max(eq.rel_error.values()) <= 1e-12
