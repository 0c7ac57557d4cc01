"""What every figure shares: the Agg backend (nothing needs a display), the floor of log axes and the saving."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

LOG_FLOOR = 1e-20
"""Where exact zeros are drawn on log axes."""


def save_figure(fig: plt.Figure, path: Path) -> Path:
    """Lay the figure out, write it to ``path`` (PNG, 120 dpi) and close it; the path back."""
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


__all__ = ["LOG_FLOOR", "save_figure", "plt"]
