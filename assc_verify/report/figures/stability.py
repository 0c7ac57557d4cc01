"""Figures of the stability analysis: the decrease regions, the certificate's paving, the sampled-data radius,
the weights over a long horizon, and a user's Lyapunov candidate over a plane of rates."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from assc_verify.drawing import plt, save_figure, tip_boxes


def _state_tip(what: str, ce: dict) -> str:
    """The hover text of a searched counterexample: where it is in the plane, and dL/dt there."""
    beta = ce.get("beta")
    gain = "the fuzzy beta" if beta is None or beta != beta or beta == "nan" else f"beta = {float(beta):.4g} N m"
    return (
        f"counterexample ({what}, {gain}): ||s|| = {ce['s_norm']:.4g}, ||W~||_F = {ce['Wt_norm']:.4g}, "
        f"t = {ce['t']:.4g} s, dL/dt = {ce['dLdt']:.4g} >= 0 where the paper claims dL/dt < 0"
    )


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
    tips = {}
    for key, ce in d["counterexamples"].items():
        if ce is not None:
            style, label = marks[key]
            ax.plot(max(ce["s_norm"], 1e-6), ce["Wt_norm"] + 1e-3, style, ms=12, label=f"counterexample ({label})",
                    gid=f"ce-{key}")  # fmt: skip
            tips[f"ce-{key}"] = _state_tip(label, ce)
    ax.set_xscale("log")
    ax.set_xlim(1e-6, 1.0)
    ax.set_ylim(0, 3 * eta2)
    ax.set_xlabel("||s|| (counterexamples at s = 0 drawn at 1e-6)")
    ax.set_ylabel("||W~||_F")
    ax.set_title("Where the paper claims dL/dt < 0, and what the search found", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3, which="both")
    return save_figure(fig, path, tips=tips)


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
    bottom = a0.get_ylim()[0]  # the limits as drawn: the boxes' tips below do not move them
    tips = tip_boxes(
        a0, [(t0, t1, bottom, b) for t0, t1, b in pav],
        [f"t in [{t0:.4g}, {t1:.4g}] s: certified ||psi - W^T h|| <= {b:.5g} N m over the tube (found sup "
         f"{eps['found']:.5g} N m over all t)" for t0, t1, b in pav],
        "paving",
    )  # fmt: skip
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
    names = {"paper": "proof's beta", "fuzzy": "fuzzy beta", "fuzzy_s_branch": "fuzzy, ||s|| branch"}
    for key, ce in d["counterexamples"].items():
        if ce is not None:
            a1.plot(max(ce["s_norm"], 1e-6), ce["Wt_norm"], "rx", ms=9, gid=f"ce-{key}")
            tips[f"ce-{key}"] = _state_tip(names.get(key, key), ce)
    box = cert["box"]
    if box is not None:  # far smaller than a marker: drawn as one, its extent in the legend
        (s0, s1), (w0, w1) = box["s_norm"], box["Wt_norm"]
        a1.plot(np.sqrt(s0 * s1), 0.5 * (w0 + w1), "s", color="tab:red", mfc="none", ms=14, mew=2,
                label=f"certified box, dL/dt > 0 (fuzzy): ||s|| in [{s0:.4g}, {s1:.4g}]", gid="box")  # fmt: skip
        lo, hi = box["dLdt"]
        tips["box"] = (
            f"certified box (fuzzy beta): ||s|| in [{s0:.4g}, {s1:.4g}], ||W~||_F in [{w0:.4g}, {w1:.4g}]: "
            f"dL/dt in [{lo:.4g}, {hi:.4g}], > 0 on every state of the box"
        )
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
    return save_figure(fig, path, tips=tips)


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
    return save_figure(fig, path)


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
    return save_figure(fig, path)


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
    return save_figure(fig, path, svg=False)
