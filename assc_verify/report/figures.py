"""Figures of the report.  The only module of the package that plots.

Each function takes result objects, draws one figure, saves it as PNG and
returns the path.  The Agg backend is used, so nothing needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from assc_verify.model.crosscheck import CrossCheckResult  # noqa: E402
from assc_verify.model.property1 import Property1Result  # noqa: E402
from assc_verify.robots.scorbot.bounds import EigenLandscape  # noqa: E402
from assc_verify.robots.scorbot.eq18_check import SkewPath  # noqa: E402
from assc_verify.trajectory import JointTrajectory  # noqa: E402

if TYPE_CHECKING:
    from assc_verify.simulation.run import Run

_FLOOR = 1e-20  # where exact zeros are drawn on log axes


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def crosscheck_errors(cc: CrossCheckResult, path: Path) -> Path:
    """Histogram of per-sample relative errors, paper vs Pinocchio, one panel per term."""
    names = list(cc.terms)
    ncols = 4
    nrows = -(-len(names) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, 2.6 * nrows + 0.6), sharex=True, squeeze=False)
    bins = np.linspace(-20, 0, 41)
    flat = axes.ravel()
    for ax in flat[len(names) :]:
        ax.set_visible(False)
    for ax, name in zip(flat, names, strict=False):
        t = cc.terms[name]
        rel = cc.sample_errors[name] / max(t.scale, _FLOOR)
        ax.hist(np.log10(np.maximum(rel, _FLOOR)), bins=bins, color="tab:blue" if t.agree else "tab:red")
        ax.axvline(np.log10(cc.tolerance.rtol), color="k", ls="--", lw=1)
        ax.set_title(f"{name} ({'agrees' if t.agree else 'DISAGREES'})", fontsize=9)
        ax.set_xlabel("log10 relative error")
        ax.set_ylabel("samples")
    fig.suptitle(
        f"Eq. (18) vs Pinocchio, {cc.samples} samples (dashed: tolerance {cc.tolerance.rtol:g}; zeros at 1e-20)",
        fontsize=10,
    )
    return _save(fig, path)


def skew_path(sp: SkewPath, path: Path) -> Path:
    """max |N + N^T| along a path, N = dM/dt - 2C, for three choices of C."""
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    for data, label, style in (
        (sp.paper, "eq. (18) C (CasADi dM/dt)", "-"),
        (sp.urdf, "Pinocchio C (RNEA-derivative dM/dt)", "--"),
        (sp.alternative, "same C dphi, not Christoffel", "-"),
    ):
        ax.semilogy(sp.t, np.maximum(data, _FLOOR), style, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max |N + N^T| [kg m^2/s]")
    ax.set_title("Property 2 along a path sweeping 80 % of each joint range (zeros drawn at 1e-20)", fontsize=10)
    ax.legend(fontsize=8, loc="center right")
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def eigen_landscape(land: EigenLandscape, p1: Property1Result, path: Path) -> Path:
    """lambda_min and lambda_max of M over the (q2, q3) box with the extrema marked."""
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 3.6))
    ext = [np.degrees(land.q3[0]), np.degrees(land.q3[-1]), np.degrees(land.q2[0]), np.degrees(land.q2[-1])]
    for ax, data, key, title in (
        (axes[0], land.lam_min, "m_min", "lambda_min(M)"),
        (axes[1], land.lam_max, "m_max", "lambda_max(M)"),
    ):
        im = ax.imshow(data, origin="lower", extent=ext, aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label="kg m^2")
        e = getattr(p1, key)
        q2, q3 = land.axes_of(e.phi)
        ax.plot(np.degrees(q3), np.degrees(q2), "r*", ms=12, label=f"{key} = {e.value:.4g}")
        ax.set_xlabel("q3 (elbow, relative) [deg]")
        ax.set_ylabel("q2 = phi2 (shoulder) [deg]")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Property 1: eigenvalues of M over the joint box (independent of q1)", fontsize=10)
    return _save(fig, path)


def joint_references(traj: JointTrajectory, path: Path) -> Path:
    """phi_d, dphi_d and ddphi_d of the reference against time (the paper does not show them)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, data, label in (
        (axes[0], traj.phi, "phi_d [rad]"),
        (axes[1], traj.dphi, "dphi_d [rad/s]"),
        (axes[2], traj.ddphi, "ddphi_d [rad/s^2]"),
    ):
        for i in range(3):
            ax.plot(traj.t, data[:, i], label=f"joint {i + 1}")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(
        f"Joint references of eq. (19) by CasADi IK (elbow {traj.elbow}; paper's absolute angles, exact rates)",
        fontsize=10,
    )
    return _save(fig, path)


def workspace_circle(traj: JointTrajectory, arm: np.ndarray, path: Path) -> Path:
    """The Cartesian circle in the workspace with the arm drawn at a few instants.

    Args:
        traj: the sampled trajectory.
        arm: (K, 4, 3) joint origins and wrist point at K instants [m].
        path: output PNG.
    """
    fig = plt.figure(figsize=(9, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*traj.p.T, "k-", lw=2, label="P_d(t), eq. (19)")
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
    ax2.set_title("top view, z = 0.4 m (arrows: direction of travel)", fontsize=9)
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    return _save(fig, path)


def _load_line(ax: plt.Axes, run: Run) -> None:
    tl = run.result.scenario.load_time
    if run.result.t[0] <= tl <= run.result.t[-1]:
        ax.axvline(tl, color="k", ls=":", lw=1)


def tracking_errors(run: Run, path: Path, title: str) -> Path:
    """Joint tracking errors e = phi_d - phi (Figs. 8, 9) with a zoom after convergence."""
    r = run.result
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(3):
        axes[0].plot(r.t, r.e[:, i], label=f"e{i + 1}")
    after = r.t >= r.scenario.convergence_time
    for i in range(3):
        axes[1].plot(r.t[after], r.e[after, i], lw=0.8)
    axes[0].set_ylabel("e [rad]")
    axes[1].set_ylabel(f"e [rad], t >= {r.scenario.convergence_time:g} s")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        _load_line(ax, run)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(title + " (dotted: load change)", fontsize=10)
    return _save(fig, path)


def control_torques(run: Run, path: Path, title: str) -> Path:
    """Control torques (Figs. 12, 13), with a 2 s window after convergence to show chattering."""
    r = run.result
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(3):
        axes[0].plot(r.t, r.tau[:, i], lw=0.8, label=f"tau{i + 1}")
    axes[0].set_yscale("symlog", linthresh=1.0)
    t0 = r.scenario.convergence_time + 10.0
    win = (r.t >= t0) & (r.t <= t0 + 2.0)
    for i in range(3):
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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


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


def lyapunov_regions(d: dict, path: Path) -> Path:
    """The (||s||, ||W~||_F) plane: the paper's decrease region, the corrected one, and the counterexamples."""
    fig, ax = plt.subplots(figsize=(7, 4))
    eta1, eta2, eta1c = d["eta1"], d["eta2"], d["corrected_eta1"]
    ax.axvline(eta1, color="tab:blue", ls="--", label=f"eta1 = {eta1:.3g} (16)")
    ax.axhline(eta2, color="tab:blue", ls=":", label=f"eta2 = Wm = {eta2:.3g} (17)")
    ax.axvline(eta1c, color="tab:green", ls="-", label=f"corrected eta1 (fuzzy beta) = {eta1c:.3g}")
    marks = {
        "paper": ("rx", "proof's beta"),
        "fuzzy": ("m+", "fuzzy beta"),
        "fuzzy_s_branch": ("r*", "fuzzy, ||s|| branch"),
    }
    for key, ce in d["counterexamples"].items():
        if ce is not None:
            style, label = marks[key]
            ax.plot(max(ce["s_norm"], 1e-6), ce["Wt_norm"] + 1e-3, style, ms=12, label=f"counterexample ({label})")
    ax.set_xscale("log")
    ax.set_xlim(1e-6, 1.0)
    ax.set_ylim(0, 3 * eta2)
    ax.set_xlabel("||s|| (counterexamples at s = 0 drawn at 1e-6)")
    ax.set_ylabel("||W~||_F")
    ax.set_title("Where the paper claims dL/dt < 0, and what the search found", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def certified_paving(d: dict, path: Path) -> Path:
    """The certificate of the UUB argument (``d``: the stability result's dict, with its ``certified``): left, the
    certified upper bound of ||psi - W^T h|| over the paving's t boxes (largest per bin) against the found
    eps_m; right, the (||s||, ||W~||_F) plane with the certified decrease region, the paper's thresholds, the
    searched counterexamples and the certified box of states where dL/dt > 0."""
    cert = d["certified"]
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4))
    pav = np.asarray(cert["paving"], dtype=float).reshape(-1, 3)
    if pav.size:
        a0.step(np.r_[pav[:, 0], pav[-1, 1]], np.r_[pav[:, 2], pav[-1, 2]], where="post", color="tab:orange", lw=1.2,
                label="certified bound, largest per t bin")  # fmt: skip
    eps = cert["eps_m"]
    a0.axhline(eps["found"], color="k", ls="--", lw=1, label=f"found sup {eps['found']:.4g} N m")
    a0.axhline(eps["bound"], color="tab:red", ls=":", lw=1, label=f"certified sup {eps['bound']:.4g} N m")
    a0.set_xlabel("t [s]")
    a0.set_ylabel("||psi - W^T h|| over the tube [N m]")
    a0.set_title(f"eps_m: {eps['boxes']} boxes, gap {eps['gap']:.1%}", fontsize=10)
    a0.legend(fontsize=7, loc="lower right")
    a0.grid(alpha=0.3)
    eta1, eta2 = d["eta1"], d["eta2"]
    top_w = 3 * max(eta2, cert["eta2_fuzzy"] / 2)
    a1.axvspan(
        cert["eta1_fuzzy"],
        1.0,
        color="tab:green",
        alpha=0.15,
        label=f"certified dL/dt < 0 (fuzzy): ||s|| > {cert['eta1_fuzzy']:.4g}",
    )
    a1.axvline(
        cert["eta1_proof"],
        color="tab:green",
        ls="--",
        label=f"certified for beta >= {cert['beta_condition']:.4g}: ||s|| > {cert['eta1_proof']:.4g}",
    )
    a1.axvline(eta1, color="tab:blue", ls=":", label=f"eta1 = {eta1:.3g} (16)")
    a1.axhline(eta2, color="tab:blue", ls="-.", lw=1, label=f"eta2 = {eta2:.3g} (17)")
    for ce in d["counterexamples"].values():
        if ce is not None:
            a1.plot(max(ce["s_norm"], 1e-6), ce["Wt_norm"], "rx", ms=9)
    box = cert["box"]
    if box is not None:  # far smaller than a marker: drawn as one, its extent in the legend
        (s0, s1), (w0, w1) = box["s_norm"], box["Wt_norm"]
        a1.plot(np.sqrt(s0 * s1), 0.5 * (w0 + w1), "s", color="tab:red", mfc="none", ms=14, mew=2,
                label=f"certified box, dL/dt > 0 (fuzzy): ||s|| in [{s0:.4g}, {s1:.4g}]")  # fmt: skip
    a1.plot([], [], "rx", label="searched counterexamples (s = 0 at 1e-6)")
    a1.set_xscale("log")
    a1.set_xlim(1e-6, 1.0)
    a1.set_ylim(-0.03 * top_w, top_w)
    a1.set_xlabel("||s||")
    a1.set_ylabel("||W~||_F")
    a1.set_title("Where dL/dt < 0 is certified, and where dL/dt > 0 is", fontsize=10)
    a1.legend(fontsize=6, loc="upper left")
    a1.grid(alpha=0.3, which="both")
    fig.tight_layout()
    return _save(fig, path)


def sampled_radius(sampled: dict[str, dict], path: Path) -> Path:
    """Spectral radius of the linearised sampled loop against the ZOH period, for each law of ``sampled``
    (the stability result's ``sampled``: name -> its ``radius_periods`` and ``radius_curve``)."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, lim in sampled.items():
        ax.loglog(lim["radius_periods"], lim["radius_curve"], "o-", ms=3, label=name.upper())
    ax.axhline(1.0, color="k", lw=1)
    ax.axvline(0.01, color="r", ls="--", label="0.01 s (paper)")
    ax.set_xlabel("control period [s]")
    ax.set_ylabel("spectral radius")
    ax.set_title("Linearised sampled loop (exact estimate, no switching, no disturbance)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def weights_horizon(horizon: dict, path: Path) -> Path:
    """||W_hat||_F and the approximation error ||psi - psi_hat|| over a long run, one line per disturbance seed
    (``horizon``: :meth:`assc_verify.stability.LongHorizon.to_dict`), with the early and the late windows."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    start, window, end = horizon["start_s"], horizon["window_s"], horizon["duration_s"]
    for s in horizon["seeds"]:
        if s["diverged"]:
            continue
        axes[0].plot(s["t"], s["weight_norm"], lw=0.6, label=f"seed {s['seed']}")
        axes[1].semilogy(s["t"], s["approximation"], lw=0.6)
    for ax in axes:
        ax.axvspan(start, start + window, color="tab:green", alpha=0.1)
        ax.axvspan(end - window, end, color="tab:red", alpha=0.1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("||W_hat||_F")
    axes[1].set_ylabel("||psi - psi_hat|| [N m]\n(max per second)")
    axes[1].set_xlabel("t [s]")
    drift, ci = horizon["drift_per_100s_mean"], horizon["drift_per_100s_interval"]
    ci_text = "" if ci is None else f" [{ci[0]:.2g}, {ci[1]:.2g}]"
    axes[0].set_title(
        f"ASSC over {end:g} s: drift of ||W_hat||_F {drift:.2g}{ci_text} per 100 s (early window green, late red)",
        fontsize=9,
    )
    axes[0].legend(fontsize=7, ncol=4)
    return _save(fig, path)


# ----------------------------------------------------------------------------- experiment (Sec. 3.2)
def experiment_errors(ex: object, path: Path, title: str, bounds: tuple[float, ...] | None = None) -> Path:
    """Joint errors of an emulated experiment (Figs. 14, 15), whole run and after convergence, with the bounds."""
    r = ex.run  # type: ignore[attr-defined]
    tc = ex.setup.convergence_time  # type: ignore[attr-defined]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(3):
        axes[0].plot(r.t, r.e[:, i], lw=0.8, label=f"e{i + 1}")
    after = r.t >= tc
    for i in range(3):
        line = axes[1].plot(r.t[after], r.e[after, i], lw=0.6)[0]
        if bounds is not None:
            for sgn in (1, -1):
                axes[1].axhline(sgn * bounds[i], color=line.get_color(), ls="--", lw=1)
    axes[0].set_ylabel("e [rad]")
    axes[1].set_ylabel(f"e [rad], t >= {tc:g} s")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(title + ("" if bounds is None else " (dashed: the paper's bounds)"), fontsize=10)
    return _save(fig, path)


def experiment_duty(runs: dict[str, object], path: Path, window: tuple[float, float]) -> Path:
    """Duty applied to each joint over a window after convergence: a clipped duty is a limit cycle."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.4 * len(runs)), squeeze=False)
    for ax, (name, ex) in zip(axes[:, 0], runs.items(), strict=True):
        r = ex.run  # type: ignore[attr-defined]
        sel = (r.t >= window[0]) & (r.t <= window[1])
        for i in range(3):
            ax.step(r.t[sel], r.signals["duty"][sel, i], where="post", lw=0.8, label=f"joint {i + 1}")
        ax.set_ylim(-1.1, 1.1)
        ax.set_ylabel("duty")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("t [s]")
    return _save(fig, path)


def experiment_warm_start(runs: dict[str, object], path: Path) -> Path:
    """||e|| of ASSC warm-started from the simulation's weights against zero weights."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for name, ex in runs.items():
        r = ex.run  # type: ignore[attr-defined]
        ax.semilogy(r.t, np.maximum(np.linalg.norm(r.e, axis=1), 1e-6), lw=0.8, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||e|| [rad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("emulated experiment, ASSC: warm start against zero weights", fontsize=10)
    return _save(fig, path)


def experiment_map(extras: dict, period: float, path: Path) -> Path:
    """The (period, K) plane (linearised stability, the paper's bounds) and the largest stable period."""
    m = extras["map"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    ax = axes[0]
    worst = np.nanmax(m.max_error / np.asarray([5e-3, 5e-3, 0.02]), axis=2)
    im = ax.pcolormesh(
        np.arange(m.periods.size + 1), np.arange(m.gains.size + 1), np.log10(worst), cmap="RdYlGn_r", vmin=-1, vmax=1
    )
    fig.colorbar(im, ax=ax, label="log10(max error / bound), worst joint")
    for i in range(m.gains.size):
        for j in range(m.periods.size):
            stable = m.radius[i, j] < 1
            ax.text(j + 0.5, i + 0.5, ("S" if stable else "U") + ("+" if m.meets_bounds[i, j] else ""),
                    ha="center", va="center", fontsize=8)  # fmt: skip
    ax.set_xticks(np.arange(m.periods.size) + 0.5, [f"{p * 1e3:g}" for p in m.periods])
    ax.set_yticks(np.arange(m.gains.size) + 0.5, [f"{k:g}" for k in m.gains])
    ax.set_xlabel("control period [ms]")
    ax.set_ylabel("K [N m s/rad]")
    ax.set_title("S/U: linearised stable/unstable; +: within the paper's bounds", fontsize=9)
    K, TK = np.asarray(extras["period_vs_K"]).T
    axes[1].loglog(K, TK * 1e3, "o-")
    axes[1].xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    axes[1].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axes[1].set_xticks([2, 5, 10, 25])
    axes[1].axhline(period * 1e3, color="k", ls="--", lw=1, label=f"paper's {period * 1e3:g} ms")
    axes[1].axvline(25.0, color="grey", ls=":", lw=1, label="paper's K = 25")
    axes[1].set_xlabel("K [N m s/rad]")
    axes[1].set_ylabel("largest stable period [ms] (50: at least)")
    axes[1].legend(fontsize=8)
    J, TJ = np.asarray(extras["period_vs_Jm"]).T
    axes[2].semilogy(J * 1e6, TJ * 1e3, "o-")
    axes[2].axhline(period * 1e3, color="k", ls="--", lw=1)
    axes[2].set_xlabel("rotor inertia J_m [1e-6 kg m^2] (0: no rotor)")
    axes[2].set_ylabel("largest stable period [ms], K = 25")
    for a in axes[1:]:
        a.grid(alpha=0.3, which="both")
    return _save(fig, path)


def embedded_budget(ev: dict, path: Path) -> Path:
    """Time of one control step on the Cortex-M4F at 168 MHz (range) against the periods that matter."""
    fig, ax = plt.subplots(figsize=(8, 3.2))
    targets = {k.split("_")[0].upper(): v["target"] for k, v in ev["checks"].items() if v.get("target")}
    for i, (name, t) in enumerate(targets.items()):
        lo, hi = t["time_per_step_s"]
        ax.barh(i, hi - lo, left=lo, height=0.5, label=f"{name}: one step")
    lines = (
        (ev["period"], "paper's 0.01 s", "-"),
        (ev["stable_period_motors"], "stable with motors", "--"),
        (ev["stable_period_ideal"], "stable, rigid body", ":"),
    )
    for T, label, ls in lines:
        ax.axvline(T, color="k", ls=ls, lw=1, label=f"{label} ({T * 1e3:.3g} ms)")
    ax.set_xscale("log")
    ax.set_yticks(range(len(targets)), list(targets))
    ax.set_xlabel("time [s] at 168 MHz")
    ax.legend(fontsize=7, loc="center right")
    ax.grid(alpha=0.3, which="both", axis="x")
    ax.set_title("generated C on the emulated Cortex-M4F: one control step against the periods", fontsize=10)
    return _save(fig, path)


def robot_error_norms(runs: dict[str, Run], path: Path, title: str) -> Path:
    """||e(t)|| of several runs on one robot (log scale), the load change marked."""
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for label, run in runs.items():
        r = run.result
        ax.semilogy(r.t, np.maximum(np.linalg.norm(r.e, axis=1), _FLOOR), lw=0.9, label=label)
    first = next(iter(runs.values()))
    _load_line(ax, first)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||e|| [rad]")
    ax.set_title(title)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def robot_tool_paths(paths: dict[str, np.ndarray], reference: np.ndarray, path: Path, title: str) -> Path:
    """The tool's path of each run against the reference circle, in the circle's plane (first two principal axes)."""
    centre = reference.mean(axis=0)
    _, _, Vt = np.linalg.svd(reference - centre)
    fig, ax = plt.subplots(figsize=(4.6, 4.4))
    ref2 = (reference - centre) @ Vt[:2].T
    ax.plot(ref2[:, 0] * 1e3, ref2[:, 1] * 1e3, "k--", lw=1.2, label="reference")
    for label, p in paths.items():
        q2 = (p - centre) @ Vt[:2].T
        ax.plot(q2[:, 0] * 1e3, q2[:, 1] * 1e3, lw=0.8, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("in-plane [mm]")
    ax.set_ylabel("in-plane [mm]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return _save(fig, path)


def candidate_rate_plane(plane: dict, path: Path, outside_rate: float = 0.0, where: str = "the state") -> Path:
    """dV/dt of a user's candidate over a plane of two joints' rates (``plane``:
    :func:`assc_verify.stability.candidate.rate_plane`): red where it increases, blue where it decreases, the zero
    level in black, the state it was drawn at marked, and (``outside_rate`` > 0: for a set point on a two-joint
    arm, where the plane is the whole rate space and dphi_d = 0) the ball ||dphi|| < outside_rate the region
    leaves out, dashed."""
    from matplotlib.colors import TwoSlopeNorm

    i, j = plane["joints"]
    axis, dV, st = plane["axis"], plane["dVdt"], plane["state"]
    fig, ax = plt.subplots(figsize=(6, 5))
    finite = dV[np.isfinite(dV)]
    span = float(np.max(np.abs(finite))) if finite.size else 1.0
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-span or -1.0, vmax=span or 1.0)
    mesh = ax.pcolormesh(axis, axis, dV.T, cmap="RdBu_r", norm=norm, shading="auto")
    fig.colorbar(mesh, ax=ax, label="dV/dt")
    if finite.size and finite.min() < 0 < finite.max():
        ax.contour(axis, axis, dV.T, levels=[0.0], colors="k", linewidths=1)
    ax.plot(st["dphi"][i], st["dphi"][j], "k*", ms=12, label=where)
    if outside_rate > 0:
        a = np.linspace(0, 2 * np.pi, 181)
        ax.plot(
            outside_rate * np.cos(a), outside_rate * np.sin(a), "k--", lw=1, label="||dphi|| < r: not in the region"
        )
    phi = ", ".join(f"{v:.3g}" for v in st["phi"])
    ax.set_xlabel(f"dphi{i + 1} [rad/s]")
    ax.set_ylabel(f"dphi{j + 1} [rad/s]")
    ax.set_title(
        f"dV/dt of {plane['candidate']} along {plane['controller']} ({plane['derivative']})\n"
        f"at phi = ({phi}) rad, t = {st['t']:.3g} s, the other rates as in the state",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="upper right")
    ax.set_aspect("equal")
    return _save(fig, path)
