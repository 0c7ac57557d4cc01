"""The one line every benchmark prints per target: the figure, the target, the ratio and whether it is met."""

from __future__ import annotations

import os


def machine() -> str:
    """The machine's size, for the figures to be read against."""
    return f"{os.cpu_count()} cores"


def target_line(what: str, value: float, target: float, unit: str, *, at_least: bool = False) -> str:
    """``what: value unit; target <= target (ratio r): met`` (``at_least`` for rates, where more is better).

    The ratio is value / target for times (below 1 meets it) and target / value for rates (below 1 meets it),
    so that a ratio under 1 always means the target is met.
    """
    ratio = target / value if at_least else value / target
    met = value >= target if at_least else value <= target
    sign = ">=" if at_least else "<="
    return (
        f"{what}: {value:,.4g} {unit}; target {sign} {target:,.4g} {unit} on {machine()} "
        f"(ratio {ratio:.2f}): {'met' if met else 'MISSED'}"
    )
