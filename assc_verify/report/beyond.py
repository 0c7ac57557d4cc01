"""Beyond the paper: does ASSC's design work on six and seven joints, and do its stability claims hold there?

``assc-verify report --robot ur5 --robot panda`` writes ``report.md``,
``results.json`` and figures for each robot:

* **the model**: the CasADi rigid-body recursion against Pinocchio (M, C, G at
  random states) and, when installed, MuJoCo;
* **the runs**: the paper's scenario (50 s, uniform disturbance of 0.5 N m
  per joint, every link's mass and inertia doubled at 30 s) along the paper's
  circle (radius 0.05 m, period 50 s) moved to the robot's tool at its home
  pose, for ASSC and ASC with the paper's gains, ASSC and ASC with scaled
  gains, and CTC;
* **the stability argument**: the UUB constants of Sec. 2.4 for n joints and
  a search for dL/dt > 0 outside the bounds (:mod:`assc_verify.stability.robot`).

The gain scaling rule (stated in the report): the torque-like gains K, K2 and
ASC's beta0 are multiplied by rho = lambda_min(M(home)) / (K h), the largest
factor that keeps K h / lambda_min(M) <= 1 at the paper's step h, a third of
RK4's real-axis stability limit.  The paper's K = K I acts on every joint
alike, so the lightest joint (a wrist) caps it: scaling K to the shoulder's
inertia (a factor of ~150 on the UR5) makes the wrist loop too stiff to
integrate.  All other gains are the paper's.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify.control.laws import Controller, make_controller
from assc_verify.study.claims import CONFIRMED, REFUTED, Claim

Progress = Callable[[str], None]


RUN_HEADER = [
    "controller",
    "status",
    "max ||e|| [rad]",
    "RMS ||e|| [rad]",
    "max tool error [mm]",
    "peak |tau| [N m]",
    "torque TV [N m/s]",
]


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3g}"


def gain_scale(robot: Any, K: float, step: float) -> float:
    """rho = lambda_min(M(home)) / (K h) (module docstring)."""
    lam = float(np.linalg.eigvalsh(robot.rigid_body.mass_matrix(robot.home))[0])
    return lam / (K * step)


def scaled(controller: Controller, rho: float) -> Controller:
    """The controller with K, K2 and beta0 (where it has them) times rho."""
    g = controller.gains
    kw = {k: getattr(g, k) * rho for k in ("K", "K2", "beta0") if hasattr(g, k)}
    return dataclasses.replace(controller, gains=dataclasses.replace(g, **kw))


def _model_check(robot: Any, samples: int, seed: int) -> dict[str, Any]:
    from assc_verify.model.crosscheck import draw_samples, sample_box

    q, dq, _ = draw_samples(np.random.default_rng(seed), *sample_box(robot.rigid_body), samples)
    rb = robot.rigid_body
    rows = [robot.dynamics.numpy_terms(q[k], dq[k]) for k in range(samples)]

    def rel(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))

    out: dict[str, Any] = {
        "samples": samples,
        "M": rel(np.stack([r.M for r in rows]), rb.mass_matrix(q)),
        "C": rel(np.stack([r.C for r in rows]), rb.coriolis_matrix(q, dq)),
        "G": rel(np.stack([r.G for r in rows]), rb.gravity(q)),
    }
    from assc_verify.model import mujoco_check

    if mujoco_check.available():
        from assc_verify.errors import EngineRefusedError

        try:
            out["mujoco"] = mujoco_check.mujoco_crosscheck(robot, samples=samples, seed=seed).to_dict()
        except EngineRefusedError as exc:  # a finding about the model, said in the section
            out["mujoco_refused"] = str(exc)
    return out


def robot_section(
    robot: Any, out: Path, *, duration: float = 50.0, samples: int = 4000, seed: int = 0, progress: Progress
) -> dict[str, Any]:
    """Everything the report says about one robot: markdown, claims, results, figures."""
    from assc_verify.control.laws import ASSC
    from assc_verify.kinematics.references import default_path, fourier_reference
    from assc_verify.model.audit import inconsistent_links
    from assc_verify.report import figures
    from assc_verify.report.common import markdown_table
    from assc_verify.simulation.run import simulate
    from assc_verify.simulation.scenario import Scenario
    from assc_verify.stability.robot import robot_stability

    t0 = time.perf_counter()
    progress(f"  {robot.describe()}")
    model = _model_check(robot, 200, seed)
    circle = default_path(robot)
    ref = fourier_reference(robot, circle)
    load_time = 30.0 if duration > 30.0 else duration / 2
    sc = Scenario(duration=duration, load_time=load_time, seed=seed, convergence_time=min(10.0, duration / 2))
    rho = gain_scale(robot, make_controller("assc").gains.K, sc.step)
    variants = {
        "ASSC (paper's gains)": make_controller("assc"),
        "ASC (paper's gains)": make_controller("asc"),
        f"ASSC (x{rho:.3g})": scaled(make_controller("assc"), rho),
        f"ASC (x{rho:.3g})": scaled(make_controller("asc"), rho),
        "CTC": make_controller("ctc"),
    }
    runs = {}
    for label, ctrl in variants.items():
        progress(f"  {robot.name}: {label}, {duration:g} s on the robot engine (compiled on first use)")
        runs[label] = simulate(ctrl, sc, robot=robot, path=circle)
    progress(f"  {robot.name}: UUB constants and the search for dL/dt > 0 ({samples} states)")
    stab = robot_stability(robot, ref, ASSC(), scenario=sc, samples=samples, seed=seed)
    stem = robot.name.replace("/", "_")
    fig_e = figures.robot_error_norms(runs, out / f"{stem}_errors.png", f"{robot.name}: tracking error").name
    from assc_verify.kinematics.fk import CasadiKinematics

    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    amap = robot.angle_map
    after = {k: r for k, r in runs.items() if k.startswith(("ASSC", "ASC"))}
    paths = {k: kin.position(amap.q_from_phi(r.result.phi[r.result.t >= load_time])) for k, r in after.items()}
    p_ref = circle.evaluate(np.linspace(0.0, circle.period, 400))[0]
    fig_p = figures.robot_tool_paths(
        paths, p_ref, out / f"{stem}_tool_paths.png", f"{robot.name}: tool after the load change"
    ).name

    def metric(run: Any, name: str) -> float | None:
        return getattr(run.metrics, name)

    rows = []
    for label, run in runs.items():
        m = run.metrics
        rows.append(
            [
                label,
                f"**diverged** at {run.result.diverged_at:.3g} s" if run.result.diverged else "bounded",
                "n/a" if m.max_error_after_convergence is None else f"{m.max_error_after_convergence:.3g}",
                f"{m.rms_error:.3g}",
                "n/a"
                if m.max_cartesian_error_after_convergence is None
                else f"{m.max_cartesian_error_after_convergence * 1e3:.3g}",
                f"{m.peak_torque:.3g}",
                "n/a" if m.chattering_tv is None else f"{m.chattering_tv:.4g}",
            ]
        )
    keys = list(runs)
    assc_p, asc_p, assc_s, asc_s = (runs[k] for k in keys[:4])
    claims = []
    bounded = not assc_p.result.diverged
    claims.append(
        Claim(
            f"beyond.{stem}.bounded",
            "ASSC keeps the closed loop bounded (with the paper's gains)",
            f"{robot.name}, {robot.n} joints",
            CONFIRMED if bounded else REFUTED,
            f"ASSC with the paper's gains {'stays bounded' if bounded else 'diverges'} over {duration:g} s "
            f"(max error after {sc.convergence_time:g} s: {_fmt(metric(assc_p, 'max_error_after_convergence'))} rad).",
            fig_e,
        )
    )
    for tag, a, b in (("paper_gains", assc_p, asc_p), ("scaled_gains", assc_s, asc_s)):
        ea, eb = metric(a, "max_error_after_convergence"), metric(b, "max_error_after_convergence")
        better = ea is not None and eb is not None and ea < eb
        claims.append(
            Claim(
                f"beyond.{stem}.better_than_asc_{tag}",
                "ASSC tracks better than ASC",
                f"{robot.name}, {tag.replace('_', ' ')}",
                CONFIRMED if better else REFUTED,
                f"max ||e|| after {sc.convergence_time:g} s: ASSC {ea:.3g} rad, ASC {eb:.3g} rad"
                if ea is not None and eb is not None
                else "a run ended before the convergence time",
                fig_e,
                None if ea is None or eb is None else float(eb - ea),
            )
        )
    claims.append(
        Claim(
            f"beyond.{stem}.beta_condition",
            "beta >= eps_m + b_d (the proof's condition on the switching gain)",
            f"Sec. 2.4 on {robot.name}",
            CONFIRMED if stab.beta_condition else REFUTED,
            f"eps_m >= {stab.eps_m:.3g} N m (sampled), b_d = {stab.b_d:.3g} N m, so beta must reach "
            f"{stab.beta_proof:.3g} N m; the fuzzy beta reaches {stab.beta_range[1]:.3g} N m.",
            None,
            float(stab.beta_range[1] - stab.beta_proof),
        )
    )
    for tag, holds, worst in (
        ("proof_beta", stab.decrease_holds, stab.refined_dLdt_proof),
        ("fuzzy_beta", stab.decrease_holds_fuzzy, stab.refined_dLdt_fuzzy),
    ):
        claims.append(
            Claim(
                f"beyond.{stem}.decrease_{tag}",
                "dL/dt < 0 outside the bounds eta1, eta2",
                f"eqs. (15)-(17) on {robot.name}, {tag.replace('_', ' ')}",
                CONFIRMED if holds else REFUTED,
                f"eta1 = {stab.eta1:.3g}, eta2 = {stab.eta2:.3g}; largest dL/dt found outside the bounds "
                f"{worst:.3g} W ({stab.samples} random states, then Powell's method from the worst)",
                None,
                float(-worst),
            )
        )
    mj = model.get("mujoco")
    mj_line = (
        f" MuJoCo's M and bias forces agree with Pinocchio to {max(mj['max_rel'].values()):.1e} and with the "
        f"recursion to {max(mj['max_rel_model'].values()):.1e}."
        if mj
        else f" {model['mujoco_refused']}."
        if "mujoco_refused" in model
        else ' MuJoCo is not installed (`pip install -e ".[mujoco]"`).'
    )
    locked = ", ".join(f"{k} = {v:g}" for k, v in robot.locked.items()) or "none"
    joints = ", ".join(robot.joint_names)
    bad = inconsistent_links(robot.source)
    consistency = (
        " Links that no rigid body can have (the audit's test), used as given: "
        + "; ".join(f"{a.name} ({a.verdict.removeprefix('inconsistent: ')})" for a in bad)
        + "."
        if bad
        else ""
    )
    md = f"""
## {robot.name} ({robot.n} joints)

Joints {joints}; tool frame {robot.tool_frame}; locked joints: {locked}.{consistency}
Home pose q = {np.round(robot.home, 4).tolist()} rad; the circle's
centre is the tool there, ({", ".join(f"{c:.4f}" for c in circle.centre)}) m, radius {circle.radius:g} m, period
{circle.period:g} s, in the plane where the tool moves most freely. The IK is solved at 256 points and held as a
Fourier series; between the points the tool misses the circle by at most {ref.task_error:.1e} m.

**Model.** The CasADi recursion against Pinocchio at {model["samples"]} states: M {model["M"]:.1e}, C {model["C"]:.1e},
G {model["G"]:.1e} (largest error relative to the term's largest entry).{mj_line}

**Runs** (the paper's scenario: {duration:g} s, disturbance +/- {sc.disturbance_amplitude:g} N m per joint, masses
and inertias x{sc.load_factor:g} at {load_time:g} s; errors after {sc.convergence_time:g} s; gain scale
rho = lambda_min(M(home)) / (K h) = {rho:.3g}):

{markdown_table(RUN_HEADER, rows)}

![errors]({fig_e})

![tool]({fig_p})

**Stability argument** (ASSC, paper's gains, n = {robot.n}): W fitted on {int(stab.domain["samples"])} states of the
domain |e_i| <= {stab.domain["e_max"]:g} rad, |de_i| <= {stab.domain["de_max"]:g} rad/s; Wm = {stab.Wm:.4g},
eps_m >= {stab.eps_m:.4g} N m (sampled), b_d = {stab.b_d:.4g} N m, eta1 = {stab.eta1:.4g}, eta2 = {stab.eta2:.4g}.
Of {stab.outside} random states outside the bounds, {stab.increasing_proof} have dL/dt > 0 with the proof's beta and
{stab.increasing_fuzzy} with the fuzzy beta; the local search reaches {stab.refined_dLdt_proof:.3g} and
{stab.refined_dLdt_fuzzy:.3g} W.
"""
    return {
        "markdown": md.strip() + "\n",
        "claims": claims,
        "figures": [fig_e, fig_p],
        "results": {
            "robot": robot.name,
            "n": robot.n,
            "source": robot.source,
            "locked": robot.locked,
            "inconsistent_links": [{"name": a.name, "verdict": a.verdict} for a in bad],
            "home": robot.home.tolist(),
            "circle": {"centre": circle.centre.tolist(), "radius": circle.radius, "period": circle.period},
            "reference_task_error_m": ref.task_error,
            "model": model,
            "gain_scale": rho,
            "runs": {k: {kk: v for kk, v in r.summary().items() if kk != "metrics"} for k, r in runs.items()},
            "stability": stab.to_dict(),
            "wall_time_s": time.perf_counter() - t0,
        },
    }


def write_robot_report(
    robots: Sequence[str],
    out: str | Path = "report_beyond",
    *,
    duration: float = 50.0,
    samples: int = 4000,
    seed: int = 0,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Write the "beyond the paper" report for the named robots (example-robot-data names or URDF files).

    Returns:
        {"report_md", "results_json", "verdicts", "wall_time_s"}.
    """
    from assc_verify.files import staged_dir, to_jsonable
    from assc_verify.report.common import markdown_table
    from assc_verify.robots.scorbot.robot import named_robot

    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    loaded = [named_robot(r) for r in robots]  # bad names are refused before anything is written
    final = Path(out)
    with staged_dir(final) as stage:
        sections = []
        for i, robot in enumerate(loaded, start=1):
            say(f"[{i}/{len(loaded)}] {robot.name}")
            sections.append(robot_section(robot, stage, duration=duration, samples=samples, seed=seed, progress=say))
        claims = [c for s in sections for c in s["claims"]]
        verdicts = {v: sum(c.verdict == v for c in claims) for v in (CONFIRMED, REFUTED)}
        table = markdown_table(
            ["claim", "where", "verdict", "evidence"], [[c.id, c.where, f"**{c.verdict}**", c.evidence] for c in claims]
        )
        md = f"""# Beyond the paper: ASSC on {", ".join(r.name for r in loaded)}

Does the design of the ASSC paper (its law, its gains, its fuzzy switching gain) work on arms with six and seven
joints, and do its stability claims hold there? Each robot is loaded from its URDF (`assc_verify.robot`), its
dynamics are the rigid-body model in CasADi (checked against Pinocchio below), and the controllers are the
library's n-joint laws: ASSC's synchronisation error runs around the ring of n joints and its RBF network has
7 x n weights. Written by `assc-verify report --robot ...` in {time.perf_counter() - t0:.0f} s.

Gain rule for the scaled runs: K, K2 and ASC's beta0 times rho = lambda_min(M(home)) / (K h), the largest factor
with K h / lambda_min(M) <= 1 at the paper's step h (a third of RK4's stability limit); the paper's scalar K acts
on the lightest joint too, which caps it. Every other gain is the paper's.

{table}

{"".join(s["markdown"] + chr(10) for s in sections)}"""
        (stage / "report.md").write_text(md)
        results = {
            "claims": [c.to_dict() for c in claims],
            "robots": [s["results"] for s in sections],
            "verdicts": verdicts,
        }
        (stage / "results.json").write_text(json.dumps(to_jsonable(results), indent=2))
    return {
        "report_md": final / "report.md",
        "results_json": final / "results.json",
        "verdicts": verdicts,
        "wall_time_s": time.perf_counter() - t0,
    }
