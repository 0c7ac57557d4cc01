"""The trajectory section: eq. (19) sampled and its inverse kinematics, both elbow branches."""

from __future__ import annotations

from typing import Any

import numpy as np

from assc_verify.report import figures
from assc_verify.report.common import (
    ReportContext,
    Section,
    fmt_angles,
)
from assc_verify.report.sentences import render
from assc_verify.report.sentences.trajectory import other_branch


def trajectory_section(ctx: ReportContext, study: Any) -> Section:
    """Eq. (19), its inverse kinematics, and the joint references (``study``: :func:`assc_verify.claims.trajectory.
    measure`)."""
    from assc_verify.claims import trajectory

    out, progress = ctx.out, ctx.progress
    traj, ev, errors = study.trajectory, study.evidence, study.closed_form_errors
    e0 = np.asarray(study.initial_error)
    other = other_branch(ev)
    progress("  drawing the trajectory figures")
    figs = {
        "references": figures.joint_references(traj, out / "trajectory_joint_references.png").name,
        "workspace": figures.workspace_circle(traj, study.arm_points, out / "trajectory_workspace.png").name,
    }
    claims = render(trajectory.PART, ev, None, figs)
    s = traj.summary()
    sig_text = f"{s['min_singular_value']:.4g} m/rad at t = {s['t_min_singular_value']:g} s"
    if errors is None:  # a robot without the paper's closed-form IK
        md = _robot_markdown(ctx.robot, study.task, s, sig_text, e0, figs)
        title = f"Reference trajectory on {ctx.robot.name}: eq. (19)'s circle at its tool, and its inverse kinematics"
    else:
        md = _paper_markdown(traj, s, sig_text, errors, e0, other, figs)
        title = "Reference trajectory: eq. (19) and its inverse kinematics"
    q_err, dq_err, ddq_err = (None, None, None) if errors is None else errors
    return Section(
        key="trajectory",
        title=title,
        claims=claims,
        markdown=md.strip() + "\n",
        results={
            "summary": s,
            "closed_form_max_q_error": q_err,
            "closed_form_max_dq_error": dq_err,
            "closed_form_max_ddq_error": ddq_err,
            "other_branch": other,
            "initial_error": e0.tolist(),
            **({} if errors is not None else _robot_results(ctx.robot, study.task)),
        },
        figures=list(figs.values()),
    )


def _paper_markdown(traj: Any, s: dict[str, Any], sig_text: str, errors: Any, e0: Any, other: str, figs: Any) -> str:
    q_err, dq_err, ddq_err = errors
    return f"""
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
| phi_d range | {fmt_angles(s["phi_min"])} .. {fmt_angles(s["phi_max"])} rad |
| max abs(dphi_d), max abs(ddphi_d) | {fmt_angles(s["dphi_max_abs"])} rad/s, {fmt_angles(s["ddphi_max_abs"])} rad/s^2 |
| within the joint limits | {s["within_limits"]} |

Other branch: {other}

The paper's initial state phi(0) = (0.01, 0.01, 0.01) rad is far from the reference's start
phi_d(0) = {fmt_angles(traj.phi[0].tolist())} rad: the initial error is e(0) = {fmt_angles(e0.tolist())} rad
(norm {np.linalg.norm(e0):.3f} rad), so every simulated run begins with a large transient.

![references]({figs["references"]})

![workspace]({figs["workspace"]})
"""


def _robot_markdown(robot: Any, circle: Any, s: dict[str, Any], sig_text: str, e0: Any, figs: Any) -> str:
    """Another robot's task: the paper's circle moved to its tool, its IK nearest the home pose."""
    locked = ", ".join(f"{k} = {v:g}" for k, v in robot.locked.items()) or "none"
    return f"""
Eq. (19) is read as on the paper's robot (a circle of radius 0.05 m and period 50 s; the printed equation has no
time variable) and moved to {robot.name} ({robot.n} joints). Joints {", ".join(robot.joint_names)}; tool frame
{robot.tool_frame}; locked joints: {locked}. Home pose q = {np.round(robot.home, 4).tolist()} rad; the circle's
centre is the tool there, ({", ".join(f"{c:.4f}" for c in circle.centre)}) m, radius {circle.radius:g} m, period
{circle.period:g} s, in the plane where the tool moves most freely. {robot.name} is not built as the paper's arm (three
revolute joints in series), so its IK has no elbow branches: CasADi's Newton IK of its tool position nearest the home
pose, solved at 256 points of one period and held as a Fourier series (the reference every run follows), with exact
rates from the series.

| quantity | value |
|---|---|
| samples (100 Hz, 50 s) | {s["n_samples"]} |
| max abs(FK(q) - P_d), Pinocchio FK | {s["max_fk_residual"]:.2e} m |
| smallest singular value of the position Jacobian along the path | {sig_text} |
| phi_d range | {fmt_angles(s["phi_min"])} .. {fmt_angles(s["phi_max"])} rad |
| max abs(dphi_d), max abs(ddphi_d) | {fmt_angles(s["dphi_max_abs"])} rad/s, {fmt_angles(s["ddphi_max_abs"])} rad/s^2 |
| within the joint limits | {s["within_limits"]} |

The runs start at the reference's start plus 0.05 rad on every joint (assumed; {robot.name} has no start of its own
in the paper): e(0) = {fmt_angles(e0.tolist())} rad (norm {np.linalg.norm(e0):.3f} rad).

![references]({figs["references"]})

![workspace]({figs["workspace"]})
"""


def _robot_results(robot: Any, circle: Any) -> dict[str, Any]:
    return {
        "robot": robot.name,
        "n": robot.n,
        "locked": robot.locked,
        "home": robot.home.tolist(),
        "circle": {"centre": circle.centre.tolist(), "radius": circle.radius, "period": circle.period},
    }
