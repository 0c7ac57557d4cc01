"""The verification report: ``report.md``, ``results.json`` and figures in one folder.

The report is assembled from sections (:data:`SECTIONS`, one function per
part of the paper).  Each section runs its computations, draws its figures,
and returns its claims, its Markdown and its machine-readable results.  The
claims of all sections make the claims table at the top of the report.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import platform
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify._check import require_type
from assc_verify.errors import KinematicsError, OptionError
from assc_verify.files import staged_dir, to_jsonable
from assc_verify.model.crosscheck import crosscheck
from assc_verify.params import assumed_rows, parameter_rows
from assc_verify.report import figures
from assc_verify.report.parallel import Job
from assc_verify.robot import Robot
from assc_verify.robots.scorbot.bounds import eigen_landscape
from assc_verify.robots.scorbot.eq18_check import Eq18Model, skew_along_path
from assc_verify.robots.scorbot.ik import ScorbotClosedFormIK
from assc_verify.robots.scorbot.realisation import realise
from assc_verify.robots.scorbot.robot import paper_params, scorbot
from assc_verify.simulation.scenario import Scenario
from assc_verify.study.claims import (
    VERDICTS,
    Claim,
    model_claims,
    parameter_claims,
    simulation_claims,
    stability_claims,
    trajectory_claims,
)
from assc_verify.trajectory import arm_points, sample_trajectory

Progress = Callable[[str], None]

PAPER = {
    "title": "Adaptive synchronous sliding control for a robot manipulator based on neural networks and fuzzy logic",
    "authors": "Dien Nguyen Duc, Thong Vu Viet",
    "venue": "International Journal of Electrical and Computer Engineering (IJECE) 14(3), 2024",
    "license": "CC BY-SA 4.0",
}


@dataclass(frozen=True)
class ReportOptions:
    """What the report computes.

    Attributes:
        samples: random samples of the model cross-check.
        seed: seed of every random generator of the report.
        urdf: URDF to check (default: the library's Scorbot-ER).
        robustness: folder of a robustness sweep (``assc-verify robustness --out DIR``) whose findings fill
            the claims table's robustness column; without it the column says "not swept".
        batch_seeds: disturbance seeds of the seeded ASSC and ASC runs.
        stability_examples: hypothesis examples per counterexample search.
        sampled_study: compute the sampled-data limit (reference-engine bisections).
        workers: processes the report's jobs run in (default: the machine's cores, at most 2; 1: all in
            this process, one after another).  The numbers do not depend on it.
    """

    samples: int = 2000
    seed: int = 0
    urdf: Path | None = None
    robustness: Path | None = None
    batch_seeds: tuple[int, ...] = tuple(range(20))
    stability_examples: int = 300
    sampled_study: bool = True
    workers: int | None = None

    def __post_init__(self) -> None:
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise OptionError("samples", self.samples, "must be an integer >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise OptionError("seed", self.seed, "must be an integer >= 0")
        from assc_verify._check import integer
        from assc_verify.model.crosscheck import MAX_SAMPLES

        # refused here, before any job starts (the model section would refuse it last, in a worker)
        integer("samples", self.samples, 1, MAX_SAMPLES, "about 5 KB of arrays per sample")
        if self.workers is not None and (
            isinstance(self.workers, bool) or not isinstance(self.workers, int) or not 1 <= self.workers <= 64
        ):
            raise OptionError("workers", self.workers, "must be an integer from 1 to 64 (or None for the default)")


@dataclass(frozen=True)
class ReportContext:
    """What every section receives: the output folder, the options, the progress callback and the paper's
    robot, resolved once from ``opts.urdf`` (the URDF is read once for the whole report).

    Attributes:
        out: the folder the section writes its figures to.
        opts: the report's options.
        progress: called with one line per step.
        robot: the paper's robot (:func:`assc_verify.robots.scorbot.robot.scorbot` of ``opts.urdf``).
        shared: values of other jobs this section reads (the stability section: ``sampled.assc`` and
            ``sampled.asc``, the sampled-data limits computed beside the other sections).
        inner_workers: worker processes a section may start itself (1 while the report's jobs already
            use every core; None: the section's own default).
    """

    out: Path
    opts: ReportOptions
    progress: Progress
    robot: Robot
    shared: dict[str, Any] = field(default_factory=dict)
    inner_workers: int | None = None


@dataclass
class Section:
    """One part of the report."""

    key: str
    title: str
    claims: list[Claim]
    markdown: str
    results: dict[str, Any]
    figures: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class ReportSummary:
    """What :func:`write_report` wrote."""

    out_dir: Path
    report_md: Path
    results_json: Path
    figures: list[Path]
    verdicts: dict[str, int]
    wall_time_s: float


def _cell(x: Any) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _value(v: Any) -> str:
    """A parameter's value for a table: a choice as it is, a number to six digits."""
    return v if isinstance(v, str) else _g(v, 6)


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    """A Markdown table of these rows under this header (each cell formatted as the report's numbers are)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _g(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def _angles(x: list[float]) -> str:
    return "(" + ", ".join(f"{v if abs(v) >= 5e-4 else 0.0:.3f}" for v in x) + ")"


# ----------------------------------------------------------------------------- sections
LINK_HEADER = ["link", "mass [kg]", "centre of mass [m]", "principal inertias [kg m^2]", "min eig pseudo-inertia"]


def model_section(ctx: ReportContext) -> Section:
    """Eq. (18) against the URDF in Pinocchio; Properties 1 and 2."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    params = paper_params(ctx.robot)  # the paper's robot: eq. (18) with its parameter table
    progress(f"  loading the URDF and cross-checking eq. (18) at {opts.samples} samples")
    urdf = ctx.robot.rigid_body
    cc = crosscheck(urdf, Eq18Model(params), samples=opts.samples, seed=opts.seed)
    progress(f"  cross-check done in {cc.wall_time_s:.2f} s; skew-symmetry along a path; eigenvalue landscape")
    sp = skew_along_path(urdf, params)
    land = eigen_landscape(params, np.array(cc.q_lower), np.array(cc.q_upper))
    progress("  drawing the model figures")
    figs = {
        "errors": figures.crosscheck_errors(cc, out / "model_crosscheck_errors.png").name,
        "skew": figures.skew_path(sp, out / "model_skew_along_path.png").name,
        "landscape": figures.eigen_landscape(land, cc.property1, out / "model_eigen_landscape.png").name,
    }
    claims = model_claims(cc, figs)

    links = realise(params)
    link_rows = []
    for link in links:
        eig = np.linalg.eigvalsh(link.pseudo_inertia)
        link_rows.append(
            [
                link.name,
                _g(link.mass),
                "(" + ", ".join(_g(c, 3) for c in link.com) + ")",
                "(" + ", ".join(_g(v) for v in np.diag(link.inertia)) + ")",
                f"{eig[0]:.2e}",
            ]
        )
    s2zz = 0.5 * (params.kappa6 - params.kappa3)
    s3zz = 0.5 * (params.kappa7 - params.kappa4)
    progress("  MuJoCo as a third engine (when installed)")
    mj_md, mj_results = _mujoco_paragraph(ctx)

    term_rows = [
        [n, f"{t.max_abs_err:.2e}", f"{t.max_rel_err:.2e}", _g(t.scale), "yes" if t.agree else "**no**"]
        for n, t in cc.terms.items()
    ]
    p1 = cc.property1
    p1_rows = [
        ["m_min = min lambda_min(M)", _g(p1.m_min.value, 5), "kg m^2", _angles(p1.m_min.phi)],
        ["m_max = max lambda_max(M)", _g(p1.m_max.value, 5), "kg m^2", _angles(p1.m_max.phi)],
        ["c_C = max ||C|| / ||dphi||", _g(p1.c_C.value, 5), "kg m^2", _angles(p1.c_C.phi)],
        [
            f"b_C = max ||C||, abs(dq_i) <= {max(p1.velocity_box):g} rad/s",
            _g(p1.b_C.value, 5),
            "kg m^2/s",
            _angles(p1.b_C.phi),
        ],
        ["b_G = max ||G||", _g(p1.b_G.value, 5), "N m", _angles(p1.b_G.phi)],
    ]
    md = f"""
The paper's closed form (eq. 18, absolute angles phi) is compared with the rigid-body dynamics that
Pinocchio computes from `urdf/scorbot_er.urdf` (relative joint angles q, phi = T q with phi3 = q2 + q3).
{cc.samples} samples (seed {cc.seed}) are drawn uniformly in the joint box
q in {_angles(cc.q_lower)} .. {_angles(cc.q_upper)} rad and
abs(dq_i), abs(ddq_i)/10 <= {cc.velocity_limit[0]:g}. A term agrees when its largest error is at most
{cc.tolerance.rtol:g} of its largest magnitude (rounding is ~1e-16; a 1 % inertial or 1 mm geometric change
gives ~1e-4 or more).

{markdown_table(["term", "max abs error", "max rel error", "scale", "agrees"], term_rows)}

Verdict of the comparison: **{"all terms agree" if cc.agree else "disagree: " + ", ".join(cc.disagreeing)}**
(wall time {cc.wall_time_s:.2f} s).

![errors]({figs["errors"]})

**Properties of both models.** M symmetric: paper {cc.symmetric["paper"]}, URDF {cc.symmetric["urdf"]};
positive definite at every sample: paper {cc.positive_definite["paper"]}, URDF {cc.positive_definite["urdf"]}.
Skew-symmetry of dM/dt - 2C (Property 2): max abs(N + N^T) = {cc.skew_paper.max_abs:.1e} for eq. (18)
(dM/dt by CasADi automatic differentiation) and {cc.skew_urdf.max_abs:.1e} for the URDF (dM/dt from
Pinocchio's RNEA derivatives); central finite differences of M agree with both exact dM/dt to
{max(cc.skew_paper.fd_max_err, cc.skew_urdf.fd_max_err):.1e}. The paper's C is the Christoffel-symbol matrix of
its own M: {cc.christoffel_paper.holds} (max difference {cc.christoffel_paper.max_abs_diff:.1e}); so is
Pinocchio's: {cc.christoffel_urdf.holds}. Property 2 depends on that choice: the factorisation
C_alt = dM/dt - (d(M dphi)/dphi)^T / 2 gives the same C dphi, but dM/dt - 2 C_alt is not skew
(max {sp.alternative.max():.3g} along the path below). G is the gradient of a potential: {cc.gravity.is_gradient}
(Jacobian asymmetry {cc.gravity.curl_max:.1e}, loop integrals {cc.gravity.loop_integral_max:.1e} J), and
of the URDF's potential energy: {cc.gravity.matches_urdf_potential}.

![skew]({figs["skew"]})

{mj_md}

**Property 1** over the joint box (grid {p1.grid}x{p1.grid} over (q2, q3), refined by IPOPT; eq. (18)
does not depend on phi1; "where" is phi in rad):

{markdown_table(["constant", "value", "unit", "where (phi)"], p1_rows)}

C is linear in dphi, so a constant b_C exists only on a bounded velocity set; the velocity box used here
is the URDF's rate limit (assumed).

![landscape]({figs["landscape"]})

**The URDF's realisation of the kappas.** The map from link masses, centres of mass and inertias to the
kappas is in `assc_verify/robots/scorbot/realisation.py`; the free choices are listed as assumed below. The paper's
table forces the second moment of each arm link across its plane to vanish:
S2zz = (kappa6 - kappa3)/2 = {s2zz:.3g} and S3zz = (kappa7 - kappa4)/2 = {s3zz:.3g} kg m^2, i.e. all mass of
the upper arm and forearm in the plane of the link axis and the pitch axis. Such links are physically possible
only on the boundary of the consistent set (smallest pseudo-inertia eigenvalue zero):

{markdown_table(LINK_HEADER, link_rows)}
"""
    return Section(
        key="model",
        title="Dynamic model: eq. (18), Properties 1 and 2",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "crosscheck": cc.to_dict(),
            "skew_path_max": {
                "paper": float(sp.paper.max()),
                "urdf": float(sp.urdf.max()),
                "alternative": float(sp.alternative.max()),
            },
            "mujoco": mj_results,
        },
        figures=list(figs.values()),
    )


MUJOCO_ROBOTS = ("scorbot", "two_link_planar", "ur5", "panda")
"""Robots the report cross-checks in MuJoCo: the paper's, the worked example and two from example-robot-data."""


def _mujoco_paragraph(ctx: ReportContext) -> tuple[str, dict[str, Any]]:
    """MuJoCo's M and bias forces against Pinocchio's and each robot's own model, or why not."""
    from assc_verify.model import mujoco_check
    from assc_verify.model.urdf_io import library_urdf
    from assc_verify.robot import load_robot

    if not mujoco_check.available():
        return (
            '**A third engine.** MuJoCo is not installed (`pip install -e ".[mujoco]"`), so its cross-check is '
            "left out.",
            {"installed": False},
        )
    rows: list[list[Any]] = []
    results: dict[str, Any] = {"installed": True}
    for name in MUJOCO_ROBOTS:
        if name == "scorbot":
            robot = ctx.robot
        elif name == "two_link_planar":
            robot = load_robot(library_urdf("two_link_planar.urdf"))
        else:
            robot = load_robot(name)
        c = mujoco_check.mujoco_crosscheck(robot, samples=200, seed=ctx.opts.seed)
        results[name] = c.to_dict()
        model = "eq. (18) through T" if name == "scorbot" else "CasADi recursion"
        rows.append(
            [
                f"{robot.name} ({robot.n} joints)",
                f"{max(c.max_rel['M'], c.max_rel['bias'], c.max_rel['G']):.1e}",
                f"{max(c.max_rel_model.values()):.1e} ({model})",
                "yes" if c.agree else "**no**",
            ]
        )
    md = f"""**A third engine.** MuJoCo reads the same URDF files with its own importer and computes M (CRB) and the
bias forces C dq + G (RNE) with its own code. Visual, collision, `<dynamics>` and `<mimic>` tags are removed
before import, fixed-joint bodies are fused (`fusestatic`), inertias are taken as written
(`balanceinertia="false"`) and the Panda's locked fingers become fixed joints (`assc_verify/model/mujoco_check.py`).
At 200 random states each, largest error relative to each term's largest entry (agreement: all below
{mujoco_check.RTOL:g}):

{markdown_table(["robot", "MuJoCo vs Pinocchio", "MuJoCo vs the robot's model", "agree"], rows)}
"""
    return md.strip(), results


def trajectory_section(ctx: ReportContext) -> Section:
    """Eq. (19), its inverse kinematics, and the joint references."""
    out, progress = ctx.out, ctx.progress
    progress("  sampling eq. (19) at 100 Hz and solving the IK (CasADi), both elbow branches")
    traj = sample_trajectory(duration=50.0, rate=100.0, elbow="up", robot=ctx.robot)
    try:
        down = sample_trajectory(duration=50.0, rate=100.0, elbow="down", robot=ctx.robot)
        other = f"elbow-down is feasible too (phi2 in [{down.phi[:, 1].min():.3f}, {down.phi[:, 1].max():.3f}] rad)."
    except KinematicsError as exc:
        other = f"elbow-down fails: {exc}."
    closed = ScorbotClosedFormIK().solve(traj.p, "up")
    q_err = float(np.abs(closed - traj.q).max())
    h = 1e-4
    path = ctx.robot.task
    qa = ScorbotClosedFormIK().solve(path.evaluate(traj.t + h)[0], "up")
    qb = ScorbotClosedFormIK().solve(path.evaluate(traj.t - h)[0], "up")
    dq_err = float(np.abs((qa - qb) / (2 * h) - traj.dq).max())
    ddq_fd = (qa - 2 * closed + qb) / h**2
    ddq_err = float(np.abs(ddq_fd - traj.ddq).max())
    phi0 = np.asarray(Scenario().phi0, dtype=float)  # the paper's start (Sec. 3.1)
    e0 = traj.phi[0] - phi0
    progress("  drawing the trajectory figures")
    k = np.linspace(0, traj.n_samples - 1, 5).astype(int)[:-1]
    figs = {
        "references": figures.joint_references(traj, out / "trajectory_joint_references.png").name,
        "workspace": figures.workspace_circle(
            traj, arm_points(ctx.robot.rigid_body, traj.q[k]), out / "trajectory_workspace.png"
        ).name,
    }
    claims = trajectory_claims(traj, other, figs)
    s = traj.summary()
    sig_text = f"{s['min_singular_value']:.4g} m/rad at t = {s['t_min_singular_value']:g} s"
    md = f"""
Eq. (19) is read as P_d(t) = [0.36 + 0.05 sin(0.04 pi t), 0.05 cos(0.04 pi t), 0.4] m (the printed
equation has no time variable). The wrist-point IK is solved with CasADi (Newton on the forward kinematics
built from the Pinocchio model, warm-started along the path, elbow up = phi3 < phi2); rates come from
exact derivatives, dq = J^-1 dp and ddq = J^-1 (ddp - dJ/dt dq), not from differences of the IK.

| quantity | value |
|---|---|
| samples (100 Hz, 50 s) | {s["n_samples"]} |
| max abs(FK(q) - P_d), Pinocchio FK | {s["max_fk_residual"]:.2e} m |
| CasADi IK vs closed-form IK, max abs(q difference) | {q_err:.2e} rad |
| exact dq vs central differences of the closed form (h = 1e-4 s) | {dq_err:.2e} rad/s |
| exact ddq vs second differences of the closed form | {ddq_err:.2e} rad/s^2 |
| smallest singular value of J along the path | {sig_text} |
| phi_d range | {_angles(s["phi_min"])} .. {_angles(s["phi_max"])} rad |
| max abs(dphi_d), max abs(ddphi_d) | {_angles(s["dphi_max_abs"])} rad/s, {_angles(s["ddphi_max_abs"])} rad/s^2 |
| within the joint limits | {s["within_limits"]} |

Other branch: {other}

The paper's initial state phi(0) = (0.01, 0.01, 0.01) rad is far from the reference's start
phi_d(0) = {_angles(traj.phi[0].tolist())} rad: the initial error is e(0) = {_angles(e0.tolist())} rad
(norm {np.linalg.norm(e0):.3f} rad), so every simulated run begins with a large transient.

![references]({figs["references"]})

![workspace]({figs["workspace"]})
"""
    return Section(
        key="trajectory",
        title="Reference trajectory: eq. (19) and its inverse kinematics",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "summary": s,
            "closed_form_max_q_error": q_err,
            "closed_form_max_dq_error": dq_err,
            "closed_form_max_ddq_error": ddq_err,
            "other_branch": other,
            "initial_error": e0.tolist(),
        },
        figures=list(figs.values()),
    )


def simulation_section(ctx: ReportContext) -> Section:
    """Closed-loop runs of every controller on the paper's scenario; Figs. 6-13; engine and step checks."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.control import CONTROLLERS, make_controller
    from assc_verify.simulation.metrics import wrist_paths
    from assc_verify.simulation.run import HEADLINE
    from assc_verify.study.assumptions import Inputs
    from assc_verify.study.simulation import simulation_evidence

    inputs = Inputs()
    sc = inputs.scenario(seed=opts.seed)
    progress(
        "  compiling (first use) and running every controller on the paper's scenario, fast engine; "
        f"{len(opts.batch_seeds)} disturbance seeds for ASSC and ASC; engine cross-check (1 s on the reference "
        "engine per controller) and step-size study"
    )
    study = simulation_evidence(
        inputs,
        seed=opts.seed,
        seeds=opts.batch_seeds,
        extras=True,
        workers=ctx.inner_workers,
        controllers=tuple(CONTROLLERS),
    )
    runs, ev, err = study.runs, study.evidence, study.approximation
    checks, steps = study.engine_check, study.step_study
    stats = {name: ev[name] for name in ("assc", "asc")}
    better_after = ev["assc_better_after_fraction"]
    a, b = runs["assc"], runs["asc"]
    assc_gains = make_controller("assc").gains
    t = a.result.t
    progress("  drawing Figs. 6-13")
    paths = {"ASSC": wrist_paths(a.result, ctx.robot), "ASC": wrist_paths(b.result, ctx.robot)}
    figs = {
        "fig6": figures.weights(a, out / "fig06_weights_assc.png", "Fig. 6: weights of ASSC").name,
        "fig7": figures.approximation(
            a, err, out / "fig07_approximation_error.png", "Fig. 7: approximation error of ASSC"
        ).name,
        "fig8": figures.tracking_errors(
            a, out / "fig08_tracking_errors_assc.png", "Fig. 8: tracking errors of ASSC"
        ).name,
        "fig9": figures.tracking_errors(
            b, out / "fig09_tracking_errors_asc.png", "Fig. 9: tracking errors of ASC"
        ).name,
        "fig10": figures.workspace_tracking(paths, t, 0.0, out / "fig10_workspace_whole_run.png").name,
        "fig11": figures.workspace_tracking(
            paths, t, sc.convergence_time, out / "fig11_workspace_after_convergence.png"
        ).name,
        "fig12": figures.control_torques(
            a, out / "fig12_control_inputs_assc.png", "Fig. 12: control inputs of ASSC"
        ).name,
        "fig13": figures.control_torques(
            b, out / "fig13_control_inputs_asc.png", "Fig. 13: control inputs of ASC"
        ).name,
    }
    claims = simulation_claims(ev, figs, inputs.rules())
    comp_rows = []
    for name, r in runs.items():
        m = r.metrics
        comp_rows.append(
            [
                name,
                make_controller(name).description,
                f"{m.rms_error:.4g}",
                f"{m.max_error_after_convergence:.3g}",
                f"{m.max_sync_error_after_convergence:.3g}",
                f"{m.max_cartesian_error_after_convergence * 1e3:.3g}",
                f"{m.chattering_tv:.4g}",
                f"{m.chattering_hf_energy:.3g}",
                f"{m.peak_torque:.4g}",
                f"{m.control_energy:.4g}",
                "yes" if r.result.diverged else "no",
            ]
        )
    check_rows = [
        [
            n,
            f"{c.max_state_difference:.2e}",
            f"{max(c.metric_differences.values()):.2e}",
            f"{c.rtf_fast:.1f}",
            f"{c.rtf_reference:.3f}",
        ]
        for n, c in checks.items()
    ]
    step_rows = [[n, f"{s.step:g}", *(f"{s.relative_difference[k]:.2e}" for k in HEADLINE)] for n, s in steps.items()]
    fast_compile = max(r.result.compile_time_s for r in runs.values())
    batch_where = (
        "in this section's process, the report's other jobs on the other cores"
        if ctx.inner_workers == 1
        else "both cores"
    )
    md = f"""
Every controller runs on the paper's scenario (50 s, uniform disturbance in [-0.5, 0.5] N m per joint redrawn
every 0.01 s with seed {opts.seed}, load doubled at 30 s, phi(0) = (0.01, 0.01, 0.01) rad) on the fast engine
(closed loop compiled with CasADi, RK4 step {sc.step:g} s, logged every {sc.log_interval:g} s). Metrics after
convergence start at t = {sc.convergence_time:g} s (assumed); chattering is measured on the logging grid.
ASSC uses the paper's gains and the assumed adaptation gain F = {assc_gains.F:g}; ASC uses the same gains and a
constant switching gain beta0 = K2 = 0.5 N m (assumed).

{
        markdown_table(
            [
                "controller",
                "law",
                "RMS abs(e) [rad]",
                "max abs(e) after [rad]",
                "max abs(ebar) after [rad]",
                "max Cartesian error after [mm]",
                "torque TV [N m/s]",
                "energy > cutoff",
                "peak tau [N m]",
                "control energy",
                "diverged",
            ],
            comp_rows,
        )
    }

Over {len(opts.batch_seeds)} disturbance seeds (fast engine, {batch_where}: {stats["assc"]["wall_s"]:.1f} s for ASSC,
{stats["asc"]["wall_s"]:.1f} s for ASC): mean RMS abs(e) ASSC {stats["assc"]["rms"]:.4g} vs ASC {
        stats["asc"]["rms"]:.4g} rad,
mean max abs(e) after convergence ASSC {stats["assc"]["max_after"]:.3g} vs ASC {stats["asc"]["max_after"]:.3g} rad,
mean torque total variation ASSC {stats["assc"]["tv"]:.4g} vs ASC {stats["asc"]["tv"]:.4g} N m/s.

**Engines.** The fast engine is checked against the reference engine (NumPy laws, Pinocchio ABA, Newton-IK
reference) over 1 s; computed torque without disturbance is smooth and must agree to rounding, the switching
laws to the integration error:

{
        markdown_table(
            [
                "controller",
                "max abs(phi_fast - phi_ref) [rad]",
                "largest metric difference (relative)",
                "real-time factor fast",
                "real-time factor reference",
            ],
            check_rows,
        )
    }

Compile time of a fast engine on first use: up to {fast_compile:.2f} s (then cached on disk). Step-size study
(step h against h/2 on the full scenario, largest relative difference of the headline metrics; target 5 %):

{markdown_table(["controller", "h [s]", *HEADLINE], step_rows)}

ASSC's metrics agree with half the step to well within 5 %. ASC's post-convergence errors do not: they are the
discrete-time chattering of its sgn term (beta0 = 0.5 N m covers the disturbance bound per joint, so in continuous
time it would slide exactly) and halve with the step, see the claim sim.assc_tracks_better.

![fig6]({figs["fig6"]})
![fig7]({figs["fig7"]})
![fig8]({figs["fig8"]})
![fig9]({figs["fig9"]})
![fig10]({figs["fig10"]})
![fig11]({figs["fig11"]})
![fig12]({figs["fig12"]})
![fig13]({figs["fig13"]})
"""
    return Section(
        key="simulation",
        title="Closed-loop simulation: Figs. 6-13",
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "runs": {n: r.summary() for n, r in runs.items()},
            "batch": {"seeds": list(opts.batch_seeds), **stats, "assc_better_after_fraction": better_after},
            "engine_check": {n: dataclasses.asdict(c) for n, c in checks.items()},
            "step_study": {n: dataclasses.asdict(s) for n, s in steps.items()},
            "evidence": ev,
        },
        figures=list(figs.values()),
    )


def parameters_section(ctx: ReportContext) -> Section:
    """The paper's kappa table judged: rigid-body fit, identifiability, physical consistency, rotor inertias."""
    opts, progress = ctx.opts, ctx.progress
    from assc_verify.model.audit import audit_urdf
    from assc_verify.robots.scorbot.validate import validate_params

    progress("  regressor fit, consistency of the family of realisations, rotor inertias, URDF audit")
    v = validate_params(seed=opts.seed, robot=ctx.robot, workers=ctx.inner_workers)
    audit = audit_urdf(ctx.robot.source)
    claims = parameter_claims(v)
    base_rows = [[k, f"{x:.6g}"] for k, x in v["base_parameters"].items() if abs(x) > 1e-12]
    link_rows = [
        [link.name, f"{link.mass:.4g}", f"{link.min_pseudo_inertia_eig:.2e}", link.verdict] for link in audit.links
    ]
    c = v["consistency"]
    md = f"""
Pinocchio's joint-torque regressor of the URDF's structure, stacked at seeded random states and fitted to the
closed form's torques: relative residual {v["regressor_residual"]:.2e}; numerical rank {v["rank"]} of
{v["n_parameters"]} (base parameters by QR with column pivoting). The non-zero base parameters and their values:

{markdown_table(["base parameter (body moved by joint . parameter)", "value"], base_rows)}

Consistency of the whole family of realisations (analytic reduction to one free mass, then a scan and a bounded
search): **{c["outcome"]}**: {c["meaning"]}. S2zz = {c["S2zz"]:.3g}, S3zz = {c["S3zz"]:.3g} kg m^2.

Audit of the library's URDF (each declared link):

{markdown_table(["link", "mass [kg]", "min eig pseudo-inertia", "verdict"], link_rows)}

Links inside boxes of the Scorbot's size (point masses, CasADi/IPOPT, several starts): realisable:
**{v["envelope_feasible"]}**; closest table's relative mismatch per kappa1..7:
{", ".join(f"{m:+.1%}" for m in v["kappa_mismatch"])}; smallest envelope that realises the table:
{v["smallest_envelope"].get("scale")} times the assumed one. With reflected rotor inertias added to kappa5..kappa7
the closest table misses by {", ".join(f"{m:+.1%}" for m in v["envelope_with_rotors"]["kappa_mismatch"])}.
"""
    return Section(
        key="parameters",
        title="The parameter table: rigid-body fit, identifiability, physical consistency",
        claims=claims,
        markdown=md.strip() + "\n",
        results={"validate_params": v, "audit": audit.to_dict()},
        figures=[],
    )


def stability_section(ctx: ReportContext) -> Section:
    """Sec. 2.4: constants, the searches, the displayed steps, the sampled-data limit."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.stability import SAMPLED_CONTROLLERS, analyse

    limits = {c: ctx.shared[f"sampled.{c}"] for c in SAMPLED_CONTROLLERS if f"sampled.{c}" in ctx.shared} or None
    if limits is not None:
        progress("  sampled-data limit: the bisections (reference-engine runs) came from their own jobs")
    res = analyse(
        examples=opts.stability_examples, seed=opts.seed, sampled=opts.sampled_study, progress=progress, limits=limits
    )
    d = res.to_dict()
    progress("  drawing the stability figures")
    figs = {"regions": figures.lyapunov_regions(d, out / "stability_regions.png").name}
    if res.sampled is not None:
        figs["sampled"] = figures.sampled_radius(d["sampled"], out / "stability_sampled_radius.png").name
    claims = stability_claims(d)
    c = res.constants
    rows = [
        ["ideal weights W", f"||W||_F = Wm = {c.Wm:.4g}", "least squares of psi by W^T h, truncated SVD"],
        ["RBF basis over the domain", f"cond {c.basis_condition:.2g}, rank {c.basis_rank}",
         f"7 broadcast centres nearly collinear (rcond {c.domain['fit_rcond']:g})"],
        ["fit residual", f"RMS {c.fit_rms:.3g} N m (psi RMS {c.psi_rms:.3g} N m)", "share of psi the network carries"],
        ["eps_m", f"{c.eps_m:.4g} N m (sample {c.eps_m_sample:.4g})", "max ||psi - W^T h||, sample then Powell search"],
        ["b_d", f"{c.b_d:.4g} N m", "||tau_d|| bound, uniform in [-0.5, 0.5] per joint"],
        ["beta the proof needs", f"{c.beta_proof:.4g} N m", "eps_m + b_d"],
        ["beta the fuzzy system gives", f"[{c.beta_range[0]:.3g}, {c.beta_range[1]:.3g}] N m", "K2 x centroid range"],
        ["eta1, eta2", f"{c.eta1:.4g}, {c.eta2:.4g}", "eqs. (16), (17)"],
        ["corrected eta1 (fuzzy beta)", f"{res.corrected_eta1:.4g}", "eta1 + (eps_m + b_d - beta_min) / lambda_min(K)"],
    ]  # fmt: skip
    md = f"""
The Lyapunov function (12) and its derivative are evaluated exactly along the true closed loop (the real
eq. 18 model, the ASSC law the simulations run, the ideal weights), not from the paper's inequality chain.
Operating domain (assumed): the reference's 50 s with abs(e_i) <= {c.domain["e_max"]:g} rad and
abs(de_i) <= {c.domain["de_max"]:g} rad/s.

{markdown_table(["quantity", "value", "how"], rows)}

Searches: hypothesis, {res.examples} examples per claim, targeted at large dL/dt and shrunk to a minimal example
(total {res.wall_time_s:.0f} s with the sampled-data study).

![regions]({figs["regions"]})
"""
    if "sampled" in figs:
        md += "\n![sampled](" + figs["sampled"] + ")\n"

    return Section(
        key="stability",
        title="Stability (Sec. 2.4): UUB constants, Lyapunov derivative, sampled-data limit",
        claims=claims,
        markdown=md.strip() + "\n",
        results=d,
        figures=list(figs.values()),
    )


def experiment_section(ctx: ReportContext) -> Section:
    """Sec. 3.2 emulated: the motors, bridge, encoder and 0.01 s digital loop; Figs. 14-16; what it would take."""
    out, opts, progress = ctx.out, ctx.opts, ctx.progress
    from assc_verify.experiment.hardware import PAPER_BOUNDS
    from assc_verify.kinematics.fk import CasadiKinematics
    from assc_verify.study.experiment import experiment_claims, experiment_evidence

    progress(
        "  emulating the experiment (ASSC and ASC warm-started, ASSC from zero weights), the loop's stability at "
        "0.01 s, each actuator effect switched off in turn, and the (period, K) map"
    )
    study = experiment_evidence(seed=opts.seed, extras=True)
    ev, runs, ex = study.evidence, study.runs, study.extras
    progress("  drawing Figs. 14-16 and the stability map")
    kin = CasadiKinematics(ctx.robot.rigid_body, ctx.robot.tool_frame)
    amap = ctx.robot.angle_map

    def wrist(e: Any) -> tuple[Any, Any]:
        r = e.run
        return kin.position(amap.q_from_phi(r.phi)), kin.position(amap.q_from_phi(r.phid))

    tc = ev["convergence_time"]
    figs = {
        "fig14": figures.experiment_errors(
            runs["assc"], out / "exp_fig14_assc_errors.png", "Fig. 14 emulated: ASSC", PAPER_BOUNDS
        ).name,
        "fig15": figures.experiment_errors(runs["asc"], out / "exp_fig15_asc_errors.png", "Fig. 15 emulated: ASC").name,
        "fig16": figures.workspace_tracking(
            {"ASSC": wrist(runs["assc"]), "ASC": wrist(runs["asc"])},
            runs["assc"].run.t,
            tc,
            out / "exp_fig16_workspace.png",
        ).name,
        "duty": figures.experiment_duty(
            {"ASSC": runs["assc"], "ASC": runs["asc"]}, out / "exp_duty.png", (tc + 10.0, tc + 11.0)
        ).name,
        "warm": figures.experiment_warm_start(
            {"warm start (simulation's weights)": runs["assc"], "zero weights": runs["assc_zero"]},
            out / "exp_warm_start.png",
        ).name,
        "map": figures.experiment_map(ex, ev["period"], out / "exp_stability_map.png").name,
    }
    claims = experiment_claims(ev, figs)

    def errs(x: list[float] | None) -> str:
        return "n/a" if x is None else ", ".join(f"{v:.2g}" for v in x)

    effect_rows = [
        [
            {"none": "(all on)", "motor": "the whole actuator (ideal torque source)"}.get(r["effect"], r["effect"]),
            f"{r['radius']:.3g}",
            "diverges" if r["diverged"] else errs(r["max_error_after_convergence"]),
            ", ".join(f"{v:.0%}" for v in r["saturated_fraction"]),
        ]
        for r in ex["effects"]
    ]
    m = ex["map"]
    j = int(np.argmin(np.abs(m.periods - ev["period"])))
    cells = zip(m.gains, m.meets_bounds[:, j], m.radius[:, j], strict=True)
    ok_K = [float(k) for k, good, rad in cells if good and rad < 1]
    ok_text = ", ".join(f"{k:g}" for k in ok_K) or "none of the grid"
    vs_K = ", ".join(f"{'>= ' if tk >= 0.05 else ''}{tk * 1e3:.3g} ms at K = {k:g}" for k, tk in ex["period_vs_K"])
    vs_J = ", ".join(f"{tj * 1e3:.3g} ms at {j:g} kg m^2" for j, tj in ex["period_vs_Jm"])
    grid_text = ", ".join(f"{k:g}" for k in m.gains)
    hw = runs["assc"].hardware
    summary = runs["assc"].summary()
    md = f"""
The experiment is emulated: each joint's DC motor (armature R = {hw.resistance:g} ohm, L = {hw.inductance * 1e3:g} mH,
k_t = k_e = {hw.torque_constant:g}, rotor {hw.rotor_inertia:g} kg m^2) turns the URDF joint through a
{hw.gear_ratio:g}:1 gearbox (efficiency {hw.gear_efficiency:g}); an L298 H-bridge on {hw.supply_voltage:g} V
(drop {hw.bridge_drop:g} V) applies a {hw.pwm_bits:g}-bit PWM duty; an encoder of {hw.encoder_counts:g} counts per
motor turn gives {ev["resolution"]:.2g} rad per count at the joint. The controller samples every {ev["period"]:g} s,
differentiates the counts for the velocity, runs the same law as the simulations, advances the weights by one Euler
step and maps torque to voltage by inverting the motor model. The rigid-body plant is eq. (18), the model the
cross-check validated; the motors add to it. Every motor number is assumed (no datasheet of the Scorbot's motor
was found) and has a range in the assumed values; the weights start from the end of the paper's simulation
(seed {opts.seed}).

Actuator scale: the rotor reflected through the gear adds {ev["reflected_inertia"]:.3g} kg m^2 to each joint
(the paper's largest link inertia is 0.011 kg m^2), back-EMF damping {ev["back_emf_damping"]:.3g} N m s/rad,
stall torque {ev["stall_torque"]:.3g} N m.

ASSC, emulated at the paper's period: max error after {tc:g} s {errs(summary["max_error_after_convergence"])} rad
(paper: {", ".join(f"{b:g}" for b in PAPER_BOUNDS)}), duty clipped at
{", ".join(f"{v:.0%}" for v in summary["saturated_fraction"])} of the instants. One 50 s emulation takes
{runs["assc"].wall_time_s:.2f} s.

![Fig. 14]({figs["fig14"]})

![Fig. 15]({figs["fig15"]})

![Fig. 16]({figs["fig16"]})

![duty]({figs["duty"]})

![warm start]({figs["warm"]})

**Each actuator effect switched off in turn** (at {ev["period"]:g} s; radius: of the linearised period, stable below 1;
errors after {tc:g} s per joint [rad]; clipped: share of the instants whose duty was clipped):

{markdown_table(["switched off", "radius", "max error after convergence", "clipped"], effect_rows)}

**What it would take.** The largest stable period with the paper's K = 25 is {ev["largest_stable_period"] * 1e3:.3g} ms
with the motors ({ev["largest_stable_period_ideal"] * 1e3:.3g} ms with an ideal torque source). Against K it is
{vs_K}; against the rotor inertia (K = 25)
{vs_J}.
At {ev["period"]:g} s the loop is stable and within the paper's bounds for K in {{{ok_text}}} N m s/rad
(grid {grid_text}).

![map]({figs["map"]})
"""
    results = {
        "evidence": ev,
        "runs": {k: v.summary() for k, v in runs.items()},
        "effects": ex["effects"],
        "period_vs_K": ex["period_vs_K"],
        "period_vs_Jm": ex["period_vs_Jm"],
        "map": m.to_dict(),
    }
    return Section(
        key="experiment",
        title="Experiment (Sec. 3.2), emulated: motors, H-bridge, encoders, 0.01 s digital loop",
        claims=claims,
        markdown=md.strip() + "\n",
        results=results,
        figures=list(figs.values()),
    )


def embedded_section(ctx: ReportContext) -> Section:
    """Sec. 3.2's microcontroller: the law as generated C, on the host and on an emulated Cortex-M4F."""
    out, progress = ctx.out, ctx.progress
    from assc_verify.embedded.check import DOUBLE_RTOL, SINGLE_RTOL, TARGET_RTOL, embedded_evidence
    from assc_verify.embedded.target import missing_tools
    from assc_verify.study.embedded import embedded_claims, loop_verdicts

    missing = missing_tools()
    progress(
        "  generating C for ASSC and ASC (single and double), building it on the host, replaying the emulated "
        "experiment through it, rerunning the experiment with it in the loop"
        + ("; cross-compiling for the Cortex-M4F and running it under QEMU" if not missing else "")
    )
    ev = embedded_evidence(out / "embedded")
    ev["loop"] = loop_verdicts(ev["loop"])  # judged by the experiment claims' rules
    figs = {}
    if any(v.get("target") for v in ev["checks"].values()):
        figs["budget"] = figures.embedded_budget(ev, out / "embedded_budget.png").name
    claims = embedded_claims(ev, figs)
    rows = []
    for k, v in ev["checks"].items():
        t = v.get("target") or {}
        rows.append(
            [
                k.replace("_", ", "),
                f"{v['host_max_rel_error']:.1e}",
                f"{v['host_rel_error']['duty']:.2g}",
                f"{t['instructions_per_step']:.0f}" if t else "-",
                f"{t['time_per_step_s'][0] * 1e6:.3g}-{t['time_per_step_s'][1] * 1e6:.3g}" if t else "-",
                f"{t['code_bytes']}" if t else "-",
                f"{t['stack_bytes']}" if t else "-",
                ("yes" if t["matches_host"] else "NO") if t else "-",
            ]
        )
    note = (
        ""
        if not missing
        else f"\nThe target check did not run here ({', '.join(missing)} missing); `scripts/embedded-check --install` "
        "installs the toolchain and QEMU.\n"
    )
    md = f"""
`assc-verify codegen` writes one control step of each adaptive law as C, by CasADi's code generation of the very
expression the emulation runs (encoder angles in; velocity by differences; the law; one explicit Euler step of
the weights; torque to duty out), with a named-argument wrapper and no heap or global state. In single precision
every literal and maths function is the float one (checked with `-Wdouble-promotion`). The C is built on the host
and replayed along the emulated experiment ({ev["checks"]["assc_single"]["steps_checked"]} steps): double precision
must equal the library to {DOUBLE_RTOL:g} relative, single to {SINGLE_RTOL:g} (duty to one PWM level). On the
target it is cross-compiled for the Cortex-M4F (`-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2`)
and run under QEMU's netduinoplus2 (STM32F405, the F407's core) with semihosting; its outputs must match the
host's single-precision ones to {TARGET_RTOL:g} of each output's scale (libm differs by an ulp or two) and the
duty to one PWM level. Instructions are counted exactly from QEMU's one-instruction-per-block trace; time at 168
MHz takes 1 to 2 cycles per instruction plus 13 for each vdiv/vsqrt.
{note}
{markdown_table(["law, precision", "host rel. error", "duty diff.", "instructions", "time [us]", "code [B]",
                 "stack [B]", "target = host"], rows)}
"""  # fmt: skip
    if "budget" in figs:
        md += f"\n![budget]({figs['budget']})\n"
    return Section(
        key="embedded",
        title="The law on the microcontroller (Sec. 3.2): generated C, host and Cortex-M4F",
        claims=claims,
        markdown=md.strip() + "\n",
        results=ev,
        figures=list(figs.values()),
    )


SECTIONS: dict[str, Callable[[ReportContext], Section]] = {
    "model": model_section,
    "parameters": parameters_section,
    "trajectory": trajectory_section,
    "simulation": simulation_section,
    "stability": stability_section,
    "experiment": experiment_section,
    "embedded": embedded_section,
}
"""Report sections in the order they appear."""


JOB_COSTS = {
    "simulation": 30.0,
    "sampled.asc": 21.0,
    "sampled.assc": 20.0,
    "stability": 17.0,
    "experiment": 16.0,
    "embedded": 13.0,
    "parameters": 6.0,
    "model": 3.0,
    "trajectory": 1.0,
}
"""Rough wall time of each job on a 2-core machine with a warm cache [s], as measured when the jobs were
split (later speed-ups shortened some; ``benchmarks/bench_report.py`` prints the current ones); they only
order the queue, longest first."""


def report_jobs(opts: ReportOptions) -> list[Job]:
    """The report's jobs: one per section of :data:`SECTIONS`, and the sampled-data bisections of ASSC and
    ASC when the stability section computes them (it then reads them)."""
    from assc_verify.stability import SAMPLED_CONTROLLERS

    sampled = opts.sampled_study and "stability" in SECTIONS
    extra = [f"sampled.{c}" for c in SAMPLED_CONTROLLERS] if sampled else []
    jobs = [
        Job(
            key,
            f"[{i}/{len(SECTIONS)}] section '{key}'",
            JOB_COSTS.get(key, 1.0),
            tuple(extra) if key == "stability" else (),
        )
        for i, key in enumerate(SECTIONS, start=1)
    ]
    jobs += [Job(k, f"job '{k}': bisection of the sampled-data limit", JOB_COSTS.get(k, 1.0)) for k in extra]
    return jobs


def _report_job(
    job: Job, out_dir: Path, opts: ReportOptions, robot: Robot, workers: int, shared: dict[str, Any], progress: Progress
) -> Any:
    """One job's value (run in a worker process, or in the report's own when ``workers`` is 1)."""
    if job.key.startswith("sampled."):
        from assc_verify.stability import SAMPLED_HORIZON
        from assc_verify.stability.sampled import sampled_limit

        return sampled_limit(job.key.split(".", 1)[1], horizon=SAMPLED_HORIZON)
    ctx = ReportContext(out_dir, opts, progress, robot, shared, inner_workers=1 if workers > 1 else None)
    return SECTIONS[job.key](ctx)


# ----------------------------------------------------------------------------- assembly
def _parameter_rows() -> list[dict[str, Any]]:
    from assc_verify.experiment.hardware import DigitalLoop, ExperimentSetup
    from assc_verify.study.assumptions import bundles

    rows = []
    for b in bundles(table=True):
        rows += parameter_rows(b.cls(), b.title)
    lp, setup = DigitalLoop(), ExperimentSetup()
    for name, value, doc in (
        ("torque_map", lp.torque_map, "torque to voltage: 'model' inverts the motor model, 'linear' is proportional"),
        ("velocity_filter", "none", "the velocity is the raw difference of two encoder readings over the period"),
        ("delay", "none", "each command is applied at once, not one period late"),
        ("warm_start", setup.warm_start, "initial weights: the last weights of the paper's simulation, not zero"),
    ):
        rows.append(
            {
                "group": "experiment digital loop",
                "name": name,
                "value": value,
                "unit": "(choice)",
                "provenance": "assumed",
                "source": "docs/assumptions.md#experiment-hardware",
                "description": doc,
                "plausible_low": None,
                "plausible_high": None,
                "plausible_scale": None,
                "plausible_reason": "a choice, not a number: each alternative is an option of assc-verify experiment",
                "swept": False,
            }
        )
    rows.append(
        {
            "group": "gains assc",
            "name": "fuzzy membership functions",
            "value": 7.0,
            "unit": "triangles",
            "provenance": "assumed",
            "source": "Figs. 2-3 shown only as pictures; docs/assumptions.md#fuzzy-gain",
            "description": "7 uniform triangles on [0, 1], peaks k/6, half-width 1/6, input and output",
            "plausible_low": None,
            "plausible_high": None,
            "plausible_scale": None,
            "plausible_reason": "a shape, not a number: compiled into the closed loop, so not swept",
            "swept": False,
        }
    )
    return rows


def _robustness_summary(sweep: dict[str, Any] | None, claims: list[Claim]) -> str:
    if sweep is None:
        return (
            "Robustness: not swept. Whether each verdict survives the assumed values' plausible ranges is "
            f"measured by `{ROBUSTNESS_COMMAND}` (about 10 minutes on 2 cores)."
        )
    ids = {c.id for c in claims}
    swept = [c for c in sweep["claims"] if c.get("id") in ids]
    robust = sum(bool(c.get("robust")) for c in swept)
    d = sweep["design"]
    fragile = [c["id"] for c in swept if not c.get("robust")]
    return (
        f"Robustness ({d['method']} design, {d['samples']} points, seed {d['seed']}, {len(d['assumptions'])} "
        f"assumptions): {len(swept)} of {len(claims)} claims swept, {robust} robust, {len(swept) - robust} fragile"
        + (f" ({', '.join(fragile)})" if fragile else "")
        + "."
    )


def write_report(
    out: str | Path = "report",
    options: ReportOptions | None = None,
    progress: Progress | None = None,
) -> ReportSummary:
    """Run every section and write ``report.md``, ``results.json`` and the figures.

    Args:
        out: output folder (created if missing).
        options: what to compute (default :class:`ReportOptions`).
        progress: called with one line per step (default: silent).

    Returns:
        :class:`ReportSummary`.
    """
    opts = ReportOptions() if options is None else options
    require_type("options", opts, ReportOptions)
    robot = scorbot(opts.urdf)  # a bad URDF is refused before anything is written
    read_robustness(opts.robustness)  # and so is a folder without a sweep
    say = progress or (lambda _msg: None)
    final_dir = Path(out) if isinstance(out, (str, Path)) and str(out) else None
    if final_dir is None:
        raise OptionError("out", out, "must be a folder path")
    with staged_dir(final_dir) as stage:
        summary = _write_report(stage, final_dir, opts, say, robot)
    return dataclasses.replace(
        summary,
        out_dir=final_dir,
        report_md=final_dir / summary.report_md.name,
        results_json=final_dir / summary.results_json.name,
        figures=[final_dir / f.relative_to(summary.out_dir) for f in summary.figures],
    )


ROBUSTNESS_COMMAND = "assc-verify robustness --out robustness && assc-verify report --robustness robustness"


def read_robustness(folder: Path | None) -> dict[str, Any] | None:
    """The ``robustness.json`` of a sweep folder, or None without a folder.

    Raises:
        OptionError: no readable sweep there.
    """
    if folder is None:
        return None
    from assc_verify.files import read_user_text
    from assc_verify.study.sweep import check_sweep_json

    path = Path(folder) / "robustness.json"
    try:
        data = json.loads(read_user_text(path, "robustness"))
    except (OptionError, json.JSONDecodeError, RecursionError) as exc:
        why = exc.reason if isinstance(exc, OptionError) else f"not JSON ({exc.__class__.__name__})"
        raise OptionError("robustness", str(folder), f"no readable robustness.json there: {why}") from None
    bad = check_sweep_json(data)
    if bad is not None:
        raise OptionError("robustness", str(folder), f"robustness.json: {bad}")
    return data


def _robustness_cell(sweep: dict[str, Any] | None, claim: Claim) -> str:
    if sweep is None:
        return "not swept"
    for c in sweep["claims"]:
        if c.get("id") == claim.id:
            text = str(c.get("summary", ""))
            if c.get("default_verdict") != claim.verdict:
                text += f"; the sweep's own default run gives {c.get('default_verdict')} (fewer seeds or examples)"
            if c.get("figure"):
                text += f" [map]({c['figure']})"
            return text
    return "not swept"


def _write_report(out_dir: Path, final_dir: Path, opts: ReportOptions, say: Progress, robot: Robot) -> ReportSummary:
    from assc_verify import __version__
    from assc_verify._workers import default_workers
    from assc_verify.report.parallel import run_jobs
    from assc_verify.report.timing import Timings

    t0 = time.perf_counter()
    jobs = report_jobs(opts)
    workers = min(opts.workers if opts.workers is not None else default_workers(), len(jobs))
    timer = Timings(say, SECTIONS, tag=workers > 1)
    if workers > 1:
        timer.progress(f"{len(jobs)} jobs on {workers} worker processes, longest first")
    values, pool = run_jobs(jobs, _report_job, (out_dir, opts, robot, workers), workers=workers, on_event=timer.event)
    sections = [values[key] for key in SECTIONS]
    cc = pool["cache"]
    timer.progress(
        f"compiled code: {cc.get('disk_hits', 0):.0f} functions loaded from the disk cache, "
        f"{cc.get('compiled', 0):.0f} compiled, {cc.get('memory_hits', 0):.0f} reused in memory "
        f"({cc.get('seconds', 0.0):.1f} s in all); simulations: {cc.get('simulations_run', 0):.0f} run, "
        f"{cc.get('simulations_reused', 0):.0f} reused"
    )
    claims = [c for s in sections for c in s.claims]
    verdicts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    params = _parameter_rows()
    assumed = assumed_rows(params)
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")

    timer.progress("writing report.md and results.json")
    sweep = read_robustness(opts.robustness)
    if sweep is not None and opts.robustness is not None:  # the verdict maps sit beside the report's own figures
        for c in sweep["claims"]:
            fig = c.get("figure")
            if fig and (Path(opts.robustness) / fig).is_file():
                shutil.copy2(Path(opts.robustness) / fig, out_dir / fig)
    claim_rows = [
        [
            c.id,
            c.quote,
            c.where,
            f"**{c.verdict}**",
            c.evidence,
            f"[{c.figure}]({c.figure})" if c.figure else "",
            _robustness_cell(sweep, c),
        ]
        for c in claims
    ]
    param_rows = [
        [r["group"], r["name"], _value(r["value"]), r["unit"], r["provenance"], r["source"], r["description"]]
        for r in params
    ]
    body = [
        f"# Verification report: {PAPER['title']}",
        "",
        f"{PAPER['authors']}, {PAPER['venue']} ({PAPER['license']}).",
        "",
        f"Generated by assc-verify {__version__} on {now} with `assc-verify report` "
        f"(samples {opts.samples}, seed {opts.seed}).",
        "",
        "## Summary",
        "",
        f"{len(claims)} claims checked: {verdicts['confirmed']} confirmed, {verdicts['refuted']} refuted, "
        f"{verdicts['not checkable']} not checkable.",
        "",
        _robustness_summary(sweep, claims),
        "",
        "## Claims",
        "",
        markdown_table(["id", "claim", "where", "verdict", "evidence", "figure", "robustness"], claim_rows),
        "",
    ]
    for i, s in enumerate(sections, start=1):
        body += [f"## {i}. {s.title}", "", s.markdown]
    body += [
        "## Parameters",
        "",
        "Every number the checks use, with its unit and provenance (paper, liu2017, manual, assumed).",
        "",
        markdown_table(["group", "name", "value", "unit", "provenance", "source", "description"], param_rows),
        "",
        "## Assumed values",
        "",
        "These values come from no source; each is a choice of the library, and the checks that use them say so. "
        "Each has a plausible range, which `assc-verify robustness` sweeps (numerical settings keep their value).",
        "",
    ]
    body += [
        f"- `{r['name']}` = {_value(r['value'])} {r['unit']} "
        f"({r['group']}): {r['description']}"
        + (
            f"; plausible {_g(r['plausible_low'])} to {_g(r['plausible_high'])} ({r['plausible_scale']}): "
            f"{r['plausible_reason']}" + ("" if r["swept"] else " (numerical setting, not swept)")
            if r.get("plausible_low") is not None
            else ""
        )
        for r in assumed
    ]
    body += [
        "",
        "## Reproduce",
        "",
        "```",
        f"assc-verify report --out {final_dir} --samples {opts.samples} --seed {opts.seed}",
        f"assc-verify crosscheck --samples {opts.samples} --seed {opts.seed} --json",
        "assc-verify trajectory --rate 100 --duration 50 --json",
        "assc-verify simulate --controller assc --json",
        f"assc-verify stability --seed {opts.seed} --json",
        ROBUSTNESS_COMMAND,
        "```",
        "",
    ]
    report_md = out_dir / "report.md"
    report_md.write_text("\n".join(body), encoding="utf-8")
    wall = time.perf_counter() - t0
    results = {
        "paper": PAPER,
        "generator": {
            "name": "assc-verify",
            "version": __version__,
            "generated_utc": now,
            "python": sys.version.split()[0],
            "platform": platform.platform(),
        },
        "options": {
            "samples": opts.samples,
            "seed": opts.seed,
            "urdf": str(opts.urdf) if opts.urdf else None,
            "robustness": str(opts.robustness) if opts.robustness else None,
        },
        "robustness": None
        if sweep is None
        else {k: sweep[k] for k in ("design", "scheduler", "workers", "wall_time_s", "claims") if k in sweep},
        "summary": verdicts,
        "claims": [c.to_dict() for c in claims],
        "sections": {s.key: {"title": s.title, "figures": s.figures, **s.results} for s in sections},
        "parameters": params,
        "assumed": assumed,
        "wall_time_s": wall,
        "timings": {**timer.to_dict(), **pool},
    }
    results_json = out_dir / "results.json"
    results_json.write_text(json.dumps(to_jsonable(results), indent=2) + "\n", encoding="utf-8")
    return ReportSummary(
        out_dir=out_dir,
        report_md=report_md,
        results_json=results_json,
        figures=[out_dir / f for s in sections for f in s.figures],
        verdicts=verdicts,
        wall_time_s=wall,
    )
