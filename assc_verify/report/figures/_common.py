"""What every figure shares: the Agg backend (nothing needs a display), the floor of log axes and the saving."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

_FLOOR = 1e-20  # where exact zeros are drawn on log axes


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


__all__ = ["_FLOOR", "_save", "plt"]
