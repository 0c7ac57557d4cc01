"""The generated C built on the host and called through ctypes: equivalence with the library's law.

:class:`HostStep` compiles the four generated files with the system C compiler into a shared
library (cached by the hash of the sources) and calls ``<name>_run`` with NumPy arrays of the
precision's type.  :func:`recorded_inputs` turns an emulated experiment into the sequence of
inputs the microcontroller saw; :func:`equivalence` runs the C and the library's CasADi function
along it and reports the largest relative difference per output.
"""

from __future__ import annotations

import ctypes
import hashlib
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from assc_verify.compiled import SampleMap, cache_dir
from assc_verify.control.laws import Controller
from assc_verify.embedded.codegen import GeneratedCode, generate_c
from assc_verify.errors import AsscError
from assc_verify.experiment.emulate import Experiment
from assc_verify.experiment.loop import STEP_INPUTS, STEP_OUTPUTS, hardware_vector
from assc_verify.kinematics.references import reference_source
from assc_verify.model.angle_map import AngleMap
from assc_verify.robot import Robot, require_robot
from assc_verify.simulation.result import SimulationResult, assemble

Array = NDArray[np.float64]
_DTYPES = {"single": (np.float32, ctypes.c_float), "double": (np.float64, ctypes.c_double)}


class BuildError(AsscError, RuntimeError):
    """The generated C did not compile (no compiler, or a compiler error)."""


def _compiler() -> str:
    for cc in ("cc", "gcc", "clang"):
        if shutil.which(cc):
            return cc
    raise BuildError("no C compiler found (cc, gcc or clang) to build the generated code on the host")


class HostStep:
    """The generated step compiled for the host; call it like the CasADi function, one step at a time."""

    def __init__(self, code: GeneratedCode) -> None:
        self.code = code
        self.dtype, ctype = _DTYPES[code.precision]
        text = "".join(p.read_text() for p in code.files)
        key = hashlib.sha256(text.encode()).hexdigest()[:20]
        lib = cache_dir() / f"{code.name}_host_{key}.so"
        if not lib.is_file():
            cc = _compiler()
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                out = Path(tmp) / lib.name
                cmd = [cc, "-O2", "-fPIC", "-shared", *map(str, code.sources), "-I", str(code.files[0].parent)]
                proc = subprocess.run([*cmd, "-o", str(out), "-lm"], capture_output=True, text=True)
                if proc.returncode != 0:
                    raise BuildError(f"the generated C did not compile: {proc.stderr.strip()[:300]}")
                out.replace(lib)
        self.library = lib
        self._fn = getattr(ctypes.CDLL(str(lib)), f"{code.name}_run")
        ptr = ctypes.POINTER(ctype)
        self._scalar = {n for n in STEP_INPUTS if code.sizes[n] == 1}
        self._fn.argtypes = [ctype if n in self._scalar else ptr for n in STEP_INPUTS] + [ptr] * len(STEP_OUTPUTS)
        self._fn.restype = ctypes.c_int
        self._ptr = ptr
        self._held: dict[str, tuple[Any, Any, Any]] = {}

    def __call__(self, **inputs: Any) -> dict[str, Array]:
        """Outputs (``duty``, ``tau``, ``W_next``, ``v``) for one step, as float64 arrays.

        An immutable input (a tuple or a read-only array, as :func:`constant_inputs` gives) that is the
        same object as at the previous call is not converted again: its buffer is kept with it.
        """
        args: list[Any] = []
        keep = []
        for n in STEP_INPUTS:
            if n in self._scalar:
                args.append(float(np.asarray(inputs[n]).reshape(-1)[0]))
                continue
            held = self._held.get(n)
            if held is not None and held[0] is inputs[n]:
                args.append(held[2])
                continue
            a = np.ascontiguousarray(np.asarray(inputs[n], dtype=self.dtype).reshape(-1))
            if a.size == 0:
                a = np.zeros(1, dtype=self.dtype)
            keep.append(a)
            args.append(a.ctypes.data_as(self._ptr))
            x = inputs[n]
            if isinstance(x, tuple) or (isinstance(x, np.ndarray) and not x.flags.writeable):
                self._held[n] = (x, a, args[-1])  # immutable: its buffer can be kept
        outs = {n: np.zeros(max(self.code.sizes[n], 1), dtype=self.dtype) for n in STEP_OUTPUTS}
        args += [outs[n].ctypes.data_as(self._ptr) for n in STEP_OUTPUTS]
        if self._fn(*args) != 0:  # pragma: no cover - the generated code returns 0
            raise BuildError("the generated step returned an error")
        return {n: outs[n][: self.code.sizes[n]].astype(np.float64) for n in STEP_OUTPUTS}


def constant_inputs(controller: Controller, loop: Any, drive: Array, robot: Robot) -> dict[str, Any]:
    """The inputs that stay the same at every step (period, gains, model, reference, drive) on ``robot`` (its model's
    nominal parameters, the reference of its own task on the elbow-up branch), the
    arrays read-only (so a step may keep their converted buffers)."""
    rb = require_robot(robot)

    def frozen(a: Any) -> Array:
        out = np.array(a, dtype=float)
        out.setflags(write=False)
        return out

    return {
        "period": loop.period,
        "gains": frozen(controller.gain_vector()),
        "model": frozen(rb.dynamics.nominal),
        "reference": frozen(reference_source(rb, None).vector()),
        "drive": frozen(drive),
    }


def recorded_inputs(controller: Controller, experiment: Experiment) -> list[dict[str, Any]]:
    """The inputs of every control step of an emulated experiment, as the microcontroller saw them."""
    robot = experiment.robot
    Tinv = robot.angle_map.T_inv
    run = experiment.run
    q = run.signals["phi_meas"] @ Tinv.T
    v = run.signals["dphi_meas"] @ Tinv.T
    loop = experiment.loop
    drive = hardware_vector(experiment.hardware, loop, experiment.effects)
    const = constant_inputs(controller, loop, drive, robot)
    steps = []
    for k in range(run.t.size):
        steps.append(
            {
                "q": q[k],
                "q_prev": q[k - 1] if k else q[0],
                "v_prev": v[k - 1] if k else np.zeros(robot.n),
                "t": run.t[k],
                "W": run.W[k] if controller.adaptive else np.zeros(0),
                **const,
            }
        )
    return steps


def reference_outputs(code: GeneratedCode, steps: list[dict[str, Any]]) -> dict[str, Array]:
    """The library's own law (the CasADi function, double precision) along the steps: name -> (N, k).

    One call of the function mapped over the steps (the same evaluation as step by step).
    """
    f = code.function
    n = len(steps)
    cols = []
    for i, name in enumerate(STEP_INPUTS):
        k = f.numel_in(i)
        cols.append(np.array([np.asarray(s[name], dtype=float).reshape(k) for s in steps]).T.reshape(k, n))
    out = f.map(n)(*cols)
    return {name: np.asarray(o, dtype=float).T.reshape(n, -1) for name, o in zip(STEP_OUTPUTS, out, strict=True)}


def c_outputs(step: HostStep, steps: list[dict[str, Any]]) -> dict[str, Array]:
    """The generated C along the steps: name -> (N, k)."""
    cols: dict[str, list[Array]] = {n: [] for n in STEP_OUTPUTS}
    for s in steps:
        out = step(**s)
        for n in STEP_OUTPUTS:
            cols[n].append(out[n])
    return {n: np.array(v) for n, v in cols.items()}


def relative_errors(a: dict[str, Array], b: dict[str, Array]) -> dict[str, float]:
    """Per output: max |a - b| over the steps, over the largest |b| of that output (its scale)."""
    out = {}
    for n in STEP_OUTPUTS:
        scale = float(np.abs(b[n]).max()) if b[n].size else 0.0
        out[n] = float(np.abs(a[n] - b[n]).max() / scale) if scale > 0 else 0.0
    return out


@dataclass(frozen=True)
class Equivalence:
    """The generated C against the library's law along a run.

    Attributes:
        precision: of the C.
        steps: control steps compared.
        rel_error: output -> max |C - library| / max |library| over the steps.
        sign_flips: the steps where a joint rate's sign differs (:func:`rate_sign_flips`).
    """

    precision: str
    steps: int
    rel_error: dict[str, float]
    sign_flips: dict[str, Any] = field(default_factory=dict)


def rate_sign_flips(got: dict[str, Array], ref: dict[str, Array], angle_map: AngleMap) -> dict[str, Any]:
    """Where the C's joint rates (in the model's coordinates, dphi = T v) have another sign than the library's.

    The laws with the model's friction (eq. 18: kappa8..10 dphi + kappa11..13 sgn(dphi)) switch their torque
    by 2 kappa11..13 where the sign of a rate differs.  In the paper's angles phi3 = q2 + q3: when the shoulder
    and the elbow motor move by opposite counts, the double-precision rate of phi3 is exactly 0 and the
    single-precision one a rounding residue of either sign.  Returns the steps with such a flip, how many of
    them have a double rate of exactly 0, and each output's relative error over the other steps.
    """
    T = angle_map.T
    r_ref, r_got = ref["v"] @ T.T, got["v"] @ T.T
    flip = (np.sign(r_ref) != np.sign(r_got)).any(axis=1)
    keep = ~flip
    without = {
        k: float(np.abs(got[k][keep] - ref[k][keep]).max() / max(float(np.abs(ref[k]).max()), 1e-300))
        if keep.any() and ref[k].size
        else 0.0
        for k in STEP_OUTPUTS
    }
    exact_zero = int((flip & (r_ref == 0.0).any(axis=1)).sum())
    return {"steps": int(flip.sum()), "double_rate_exactly_zero": exact_zero, "rel_error_without": without}


def equivalence(
    controller: Controller, precision: str, experiment: Experiment, out: str | Path, *, every: int = 1
) -> tuple[Equivalence, GeneratedCode, HostStep]:
    """Generate, build and compare along the recorded steps of ``experiment`` (every ``every``-th step), on the
    experiment's robot."""
    code = generate_c(controller, precision, out, robot=experiment.robot)
    host = HostStep(code)
    steps = recorded_inputs(controller, experiment)[::every]
    ref = reference_outputs(code, steps)
    got = c_outputs(host, steps)
    flips = rate_sign_flips(got, ref, experiment.robot.angle_map)
    return Equivalence(precision, len(steps), relative_errors(got, ref), flips), code, host


_PLANT: dict[tuple[Any, ...], Any] = {}


def _plant_period(controller: Controller, substeps: int, robot: Robot) -> Any:
    """The experiment's plant over one control period under a held voltage, compiled (cached)."""
    import casadi as ca

    from assc_verify.compiled import compile_function
    from assc_verify.experiment.loop import experiment_engine

    eng = experiment_engine(controller, substeps, robot)
    key = eng.key
    if key not in _PLANT:
        st, n = eng.plant_step, eng.n
        x, V, tau = ca.MX.sym("x", st.size1_in(0)), ca.MX.sym("V", n), ca.MX.sym("tau", n)
        P = ca.MX.sym("P", st.size1_in(3))
        folded = st.fold(substeps)(x, ca.repmat(V, 1, substeps), ca.repmat(tau, 1, substeps), ca.repmat(P, 1, substeps))
        fn = ca.Function(f"{controller.name}_plant_period_{substeps}", [x, V, tau, P], [folded])
        _PLANT[key] = compile_function(fn).function
    return _PLANT[key]


def run_with_step(
    controller: Controller,
    step: Any,
    *,
    duration: float = 50.0,
    W0: Array | None = None,
    hardware: Any = None,
    loop: Any = None,
    robot: Robot,
) -> SimulationResult:
    """The emulated experiment with an external control step in the loop (the generated C, say).

    The plant, encoder and timing are those of :meth:`assc_verify.experiment.loop.ExperimentEngine.run` (all
    actuator effects on, no delay) on ``robot``; ``step(**inputs)`` replaces the compiled
    law.  With the double-precision C it reproduces the compiled loop (tested), so a difference with the
    single-precision C is the precision's.  The result is the experiment's (engine ``"experiment"``); its
    ``duty_raw`` is the clipped duty (the C returns no other) and it logs no energies.
    """
    import time as _time

    from assc_verify.experiment.hardware import DigitalLoop, Effects, Hardware
    from assc_verify.experiment.loop import encoder_counts, experiment_scenario, loop_parameters, measured_angles
    from assc_verify.simulation.compiled_engine import initial_angles
    from assc_verify.simulation.tables import initial_reference

    rb = require_robot(robot)
    hw = Hardware() if hardware is None else hardware
    lp = DigitalLoop() if loop is None else loop
    eff = Effects()
    if lp.delay:
        raise AsscError("run_with_step runs without the one-period delay")
    a = hardware_vector(hw, lp, eff)
    res, v_eff = a[11], hw.supply_voltage - hw.bridge_drop
    scenario = experiment_scenario(duration, lp)
    source = reference_source(rb, None, scenario.elbow)
    P = loop_parameters(controller, lp, a, rb, source)
    plant = _plant_period(controller, lp.substeps, rb)
    Tinv, T, nj = rb.angle_map.T_inv, rb.angle_map.T, rb.n
    n = scenario.n_logs
    phi0 = initial_angles(rb, scenario, initial_reference(source)[:nj])
    Xp = np.concatenate([phi0, np.zeros(5 * nj)])
    q_prev = measured_angles(Tinv @ phi0, res)
    v = np.zeros(nj)
    W = controller.initial_weights(nj) if W0 is None else np.asarray(W0, dtype=float)
    const = constant_inputs(controller, lp, a, rb)
    names = ("phi", "dphi", "phid", "dphid", "ddphid", "tau", "duty", "duty_raw", "phi_meas", "dphi_meas")
    log = {k: np.full((n, nj), np.nan) for k in names}
    Ws = np.full((n, W.size), np.nan)
    cur = np.full((n, nj), np.nan)
    t0 = _time.perf_counter()
    div = None
    for k in range(n):
        t = k * lp.period
        q = measured_angles(Tinv @ Xp[0:nj], res)
        out = step(q=q, q_prev=q_prev, v_prev=v, t=t, W=W, **const)
        log["phi"][k], log["dphi"][k], cur[k], Ws[k] = Xp[0:nj], Xp[nj : 2 * nj], Xp[2 * nj : 3 * nj], W
        log["duty"][k], log["tau"][k] = out["duty"], out["tau"]
        log["duty_raw"][k] = out["duty"]  # the C returns the clipped duty only
        log["phi_meas"][k], log["dphi_meas"][k] = T @ q, T @ out["v"]
        Xp = np.asarray(plant(Xp, out["duty"] * v_eff, np.zeros(nj), P)).ravel()
        q_prev, v, W = q, out["v"], out["W_next"]
        if not np.all(np.isfinite(Xp)) or np.abs(Xp[nj : 2 * nj]).max() > scenario.divergence_rate:
            div = (k + 1) * lp.period
            n = k + 1
            break
    # the reference of every period in one call (the same function, point by point)
    ts = np.arange(n) * lp.period
    log["phid"][:n], log["dphid"][:n], log["ddphid"][:n] = SampleMap(source.function(), n)(ts, const["reference"])
    log["current"] = cur
    if res > 0:  # the encoder's counts, as the compiled loop logs them
        log["counts"] = encoder_counts(log["phi_meas"], res, rb.angle_map)
    return assemble(
        controller.name,
        "experiment",
        scenario,
        phi=log["phi"][:n],
        dphi=log["dphi"][:n],
        W=Ws[:n],
        tau_d=np.zeros((n, nj)),
        channels={k_: v_[:n] for k_, v_ in log.items() if k_ not in ("phi", "dphi")},
        diverged_at=div,
        wall_time_s=_time.perf_counter() - t0,
        info={"robot": rb.name, "step": getattr(step, "code", None) and step.code.name},
        robot=rb,
    )
