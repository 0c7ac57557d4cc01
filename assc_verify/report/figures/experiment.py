"""Figures of the emulated experiment and the embedded target: errors, duty, warm start, the (period, K) map,
the cycle budget."""

from __future__ import annotations

from pathlib import Path

import matplotlib.ticker
import numpy as np

from assc_verify.drawing import plt, save_figure, tip_boxes
from assc_verify.experiment.hardware import PAPER_BOUNDS


def experiment_errors(ex: object, path: Path, title: str, bounds: tuple[float, ...] | None = None) -> Path:
    """Joint errors of an emulated experiment (Figs. 14, 15), whole run and after convergence, with the bounds."""
    r = ex.run  # type: ignore[attr-defined]
    tc = ex.setup.convergence_time  # type: ignore[attr-defined]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5))
    for i in range(r.e.shape[1]):
        axes[0].plot(r.t, r.e[:, i], lw=0.8, label=f"e{i + 1}")
    after = r.t >= tc
    for i in range(r.e.shape[1]):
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
    return save_figure(fig, path)


def experiment_duty(runs: dict[str, object], path: Path, window: tuple[float, float]) -> Path:
    """Duty applied to each joint over a window after convergence: a clipped duty is a limit cycle."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.4 * len(runs)), squeeze=False)
    for ax, (name, ex) in zip(axes[:, 0], runs.items(), strict=True):
        r = ex.run  # type: ignore[attr-defined]
        sel = (r.t >= window[0]) & (r.t <= window[1])
        for i in range(r.signals["duty"].shape[1]):
            ax.step(r.t[sel], r.signals["duty"][sel, i], where="post", lw=0.8, label=f"joint {i + 1}")
        ax.set_ylim(-1.1, 1.1)
        ax.set_ylabel("duty")
        ax.set_title(name, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3)
    axes[-1, 0].set_xlabel("t [s]")
    return save_figure(fig, path)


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
    return save_figure(fig, path)


def experiment_map(extras: dict, period: float, path: Path) -> Path:
    """The (period, K) plane (linearised stability, the paper's bounds) and the largest stable period."""
    m = extras["map"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    ax = axes[0]
    paper_arm = m.max_error.shape[2] == len(PAPER_BOUNDS)  # the paper's bounds are its three joints'
    worst = np.nanmax(m.max_error / (np.asarray(PAPER_BOUNDS) if paper_arm else 1.0), axis=2)
    im = ax.pcolormesh(
        np.arange(m.periods.size + 1), np.arange(m.gains.size + 1), np.log10(worst), cmap="RdYlGn_r",
        vmin=-1 if paper_arm else None, vmax=1 if paper_arm else None,
    )  # fmt: skip
    fig.colorbar(im, ax=ax, label="log10(max error / bound), worst joint" if paper_arm else "log10(max error [rad])")
    cells, texts = [], []
    for i in range(m.gains.size):
        for j in range(m.periods.size):
            stable = m.radius[i, j] < 1
            ax.text(j + 0.5, i + 0.5, ("S" if stable else "U") + ("+" if m.meets_bounds[i, j] else ""),
                    ha="center", va="center", fontsize=8)  # fmt: skip
            cells.append((j, j + 1, i, i + 1))
            ratio = f"{worst[i, j]:.3g}" + (" of the paper's bound" if paper_arm else " rad")
            texts.append(
                f"period {m.periods[j] * 1e3:g} ms, K = {m.gains[i]:g} N m s/rad: spectral radius "
                f"{m.radius[i, j]:.4g} (linearised {'stable' if stable else 'unstable'}); worst joint's max error "
                f"{ratio}; within the paper's bounds: {'yes' if m.meets_bounds[i, j] else 'no'}"
            )
    tips = tip_boxes(ax, cells, texts, "cell")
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
    return save_figure(fig, path, tips=tips)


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
    return save_figure(fig, path)
