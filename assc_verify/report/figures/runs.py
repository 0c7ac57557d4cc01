"""Figures of closed-loop runs: the reference, the tracking errors, torques, weights, approximation and the
workspace, on the paper's robot and on others."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from assc_verify.drawing import plt, save_figure
from assc_verify.trajectory import JointTrajectory

if TYPE_CHECKING:
    from assc_verify.simulation.run import Run


def joint_references(traj: JointTrajectory, path: Path) -> Path:
    """phi_d, dphi_d and ddphi_d of the reference against time (the paper does not show them)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, data, label in (
        (axes[0], traj.phi, "phi_d [rad]"),
        (axes[1], traj.dphi, "dphi_d [rad/s]"),
        (axes[2], traj.ddphi, "ddphi_d [rad/s^2]"),
    ):
        for i in range(data.shape[1]):
            ax.plot(traj.t, data[:, i], label=f"joint {i + 1}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    branch = f"elbow {traj.elbow}" if traj.elbow in ("up", "down") else "the solution nearest the home pose"
    fig.suptitle(
        f"Joint references of eq. (19) by CasADi IK ({branch}; paper's absolute angles, exact rates)"
        if traj.elbow in ("up", "down")
        else f"Joint references of the task by CasADi IK ({branch}; the model's angles, exact rates)",
        fontsize=10,
    )
    return save_figure(fig, path)


def workspace_circle(traj: JointTrajectory, arm: np.ndarray, path: Path) -> Path:
    """The Cartesian circle in the workspace with the arm drawn at a few instants.

    Args:
        traj: the sampled trajectory.
        arm: (K, joints + 1, 3) joint origins and the tool point at K instants [m].
        path: output PNG.
    """
    fig = plt.figure(figsize=(9, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*traj.p.T, "k-", lw=2, label="P_d(t), eq. (19)" if traj.elbow in ("up", "down") else "P_d(t), the task")
    for k in range(arm.shape[0]):
        ax.plot(*arm[k].T, "o-", lw=1.5, ms=3)
    ax.plot([0, 0], [0, 0], [0, arm[0, 1, 2]], "k:", lw=1)
    pts = np.vstack([traj.p, arm.reshape(-1, 3), np.zeros((1, 3))])
    ax.set_box_aspect(np.ptp(pts, axis=0) + 1e-3)
    ax.set_yticks([round(float(pts[:, 1].min()), 2), round(float(pts[:, 1].max()), 2)])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("workspace (arm at evenly spaced instants)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(traj.p[:, 0], traj.p[:, 1], "k-", lw=2)
    ax2.plot(traj.p[0, 0], traj.p[0, 1], "go", label="t = 0")
    step = max(1, traj.n_samples // 8)
    d = traj.dp[::step, :2] / np.maximum(np.linalg.norm(traj.dp[::step, :2], axis=1, keepdims=True), 1e-300)
    arrow = 0.15 * float(np.ptp(traj.p[:, 0]) or 1.0)
    ax2.quiver(
        traj.p[::step, 0],
        traj.p[::step, 1],
        arrow * d[:, 0],
        arrow * d[:, 1],
        angles="xy",
        scale_units="xy",
        scale=1,
        color="tab:blue",
        width=5e-3,
    )
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("y [m]")
    z = traj.p[:, 2]
    plane = f"z = {float(z[0]):.3g} m" if np.ptp(z) < 1e-9 else f"z from {z.min():.3g} to {z.max():.3g} m"
    ax2.set_title(f"top view, {plane} (arrows: direction of travel)", fontsize=9)
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return save_figure(fig, path)


def _load_line(ax: plt.Axes, run: Run) -> None:
    tl = run.result.scenario.load_time
    if run.result.t[0] <= tl <= run.result.t[-1]:
        ax.axvline(tl, color="k", ls=":", lw=1)


def tracking_errors(run: Run, path: Path, title: str) -> Path:
    """Joint tracking errors e = phi_d - phi (Figs. 8, 9) with a zoom after convergence."""
    r = run.result
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(r.e.shape[1]):
        axes[0].plot(r.t, r.e[:, i], label=f"e{i + 1}")
    after = r.t >= r.scenario.convergence_time
    for i in range(r.e.shape[1]):
        axes[1].plot(r.t[after], r.e[after, i], lw=0.8)
    axes[0].set_ylabel("e [rad]")
    axes[1].set_ylabel(f"e [rad], t >= {r.scenario.convergence_time:g} s")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        _load_line(ax, run)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(title + " (dotted: load change)", fontsize=10)
    return save_figure(fig, path)


def control_torques(run: Run, path: Path, title: str) -> Path:
    """Control torques (Figs. 12, 13), with a 2 s window after convergence to show chattering."""
    r = run.result
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(r.tau.shape[1]):
        axes[0].plot(r.t, r.tau[:, i], lw=0.8, label=f"tau{i + 1}")
    axes[0].set_yscale("symlog", linthresh=1.0)
    t0 = r.scenario.convergence_time + 10.0
    win = (r.t >= t0) & (r.t <= t0 + 2.0)
    for i in range(r.tau.shape[1]):
        axes[1].plot(r.t[win], r.tau[win, i], lw=0.8)
    axes[0].set_ylabel("tau [N m] (symlog)")
    axes[1].set_ylabel("tau [N m], 2 s window")
    axes[1].set_xlabel("t [s]")
    _load_line(axes[0], run)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    m = run.metrics
    axes[0].set_title(
        f"{title}: total variation {m.chattering_tv:.0f} N m/s, peak {m.peak_torque:.0f} N m", fontsize=10
    )
    return save_figure(fig, path)


def weights(run: Run, path: Path, title: str) -> Path:
    """The weights W_hat(t), every one of them (Fig. 6: the paper's 21)."""
    r = run.result
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(r.t, r.W, lw=0.8)
    _load_line(ax, run)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("W_hat entries")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def approximation(run: Run, err: np.ndarray, path: Path, title: str) -> Path:
    """||psi - psi_hat|| along the run (Fig. 7), against the paper's 1e-5."""
    r = run.result
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.semilogy(r.t, np.maximum(err, 1e-12), lw=0.8, label="||psi - psi_hat||")
    ax.axhline(1e-5, color="r", ls="--", label="1e-5 (paper, Fig. 7)")
    _load_line(ax, run)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("N m")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return save_figure(fig, path)


def workspace_tracking(
    paths: dict[str, tuple[np.ndarray, np.ndarray]], t: np.ndarray, t_from: float, path: Path
) -> Path:
    """Wrist point against the reference in the x-y plane and in height (Figs. 10, 11)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    sel = t >= t_from
    ref = next(iter(paths.values()))[1]
    axes[0].plot(ref[sel, 0], ref[sel, 1], "k--", lw=2, label="reference")
    for name, (act, _) in paths.items():
        axes[0].plot(act[sel, 0], act[sel, 1], lw=1, label=name)
        axes[1].plot(t[sel], (act[sel, 2] - ref[sel, 2]) * 1e3, lw=0.8, label=name)
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"wrist point, t >= {t_from:g} s", fontsize=10)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("z error [mm]")
    axes[1].set_title("height error", fontsize=10)
    for ax in axes:
        ax.grid(alpha=0.3)
    return save_figure(fig, path)


def run_figures(run: Run, folder: Path) -> list[Path]:
    """The figures of one ``assc-verify simulate --plot`` run."""
    name = run.result.controller
    out = [
        tracking_errors(run, folder / f"{name}_tracking_errors.png", f"Tracking errors of {name.upper()}"),
        control_torques(run, folder / f"{name}_control_torques.png", f"Control torques of {name.upper()}"),
    ]
    if run.result.W.shape[1]:
        out.append(weights(run, folder / f"{name}_weights.png", f"Weights of {name.upper()}"))
        err = run.approximation_error()
        if err is not None:
            out.append(
                approximation(
                    run, err, folder / f"{name}_approximation_error.png", f"Approximation error of {name.upper()}"
                )
            )
    return out
