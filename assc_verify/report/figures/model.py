"""Figures of the model section: the cross-check's errors, the skew-symmetry along the path, the inertia's
eigenvalues."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from assc_verify.drawing import LOG_FLOOR, plt, save_figure
from assc_verify.model.crosscheck import CrossCheckResult
from assc_verify.model.property1 import Property1Result
from assc_verify.robots.scorbot.bounds import EigenLandscape
from assc_verify.robots.scorbot.eq18_check import SkewPath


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
        rel = cc.sample_errors[name] / max(t.scale, LOG_FLOOR)
        ax.hist(np.log10(np.maximum(rel, LOG_FLOOR)), bins=bins, color="tab:blue" if t.agree else "tab:red")
        ax.axvline(np.log10(cc.tolerance.rtol), color="k", ls="--", lw=1)
        ax.set_title(f"{name} ({'agrees' if t.agree else 'DISAGREES'})", fontsize=9)
        ax.set_xlabel("log10 relative error")
        ax.set_ylabel("samples")
    model = cc.extra.get("model", "eq. (18)")
    side = "Eq. (18)" if model == "eq. (18)" else model
    fig.suptitle(
        f"{side} vs Pinocchio, {cc.samples} samples (dashed: tolerance {cc.tolerance.rtol:g}; zeros at 1e-20)",
        fontsize=10,
    )
    return save_figure(fig, path)


def skew_path(sp: SkewPath, path: Path) -> Path:
    """max |N + N^T| along a path, N = dM/dt - 2C, for three choices of C."""
    fig, ax = plt.subplots(figsize=(7.5, 3.2))
    for data, label, style in (
        (sp.paper, "eq. (18) C (CasADi dM/dt)", "-"),
        (sp.urdf, "Pinocchio C (RNEA-derivative dM/dt)", "--"),
        (sp.alternative, "same C dphi, not Christoffel", "-"),
    ):
        ax.semilogy(sp.t, np.maximum(data, LOG_FLOOR), style, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max |N + N^T| [kg m^2/s]")
    ax.set_title("Property 2 along a path sweeping 80 % of each joint range (zeros drawn at 1e-20)", fontsize=10)
    ax.legend(fontsize=8, loc="center right")
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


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
    return save_figure(fig, path, svg=False)  # two rasters: the PNG alone
