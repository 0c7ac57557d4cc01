"""The figures' saving (assc_verify.drawing): the PNG, the SVG beside it with its long lines decimated by M4, and
the hover texts it carries."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from assc_verify.drawing import add_tips, decimate_lines, m4_indices, pin_legends, plt, save_figure, tip_boxes

SVG = "{http://www.w3.org/2000/svg}"


def _m4_by_loop(y: np.ndarray, columns: np.ndarray) -> list[int]:
    """M4 written the slow, obvious way: for each column, its first, last, lowest and highest point."""
    keep: set[int] = set()
    for c in np.unique(columns):
        idx = [i for i in range(y.size) if columns[i] == c]
        low = min(idx, key=lambda i: (y[i], i))
        high = max(idx, key=lambda i: (y[i], -i))
        keep |= {idx[0], idx[-1], low, high}
    return sorted(keep)


def test_m4_keeps_each_columns_first_last_lowest_and_highest_point() -> None:
    """Two computations of M4 on a random walk over uneven columns: the vectorised one (lexsort per column) and a
    loop over the columns; they must keep the same indices exactly (ties in y may pick another index of the
    same value, so the kept values are compared too)."""
    rng = np.random.default_rng(3)
    for n in (1, 2, 17, 5000):
        y = np.cumsum(rng.normal(size=n))
        columns = np.sort(rng.integers(0, max(1, n // 7), size=n))
        got = m4_indices(np.arange(n, dtype=float), y, columns)
        want = _m4_by_loop(y, columns)
        assert np.array_equal(y[got], y[want]) and len(got) == len(want)
        for c in np.unique(columns):  # every column's extremes survive: no peak is lost
            in_c = columns == c
            kept = np.isin(np.arange(n), got) & in_c
            assert y[kept].max() == y[in_c].max() and y[kept].min() == y[in_c].min()


def test_m4_objects_to_columns_out_of_order_and_to_mismatched_lengths() -> None:
    with pytest.raises(ValueError, match="non-decreasing"):
        m4_indices(np.arange(3.0), np.arange(3.0), np.array([0, 2, 1]))
    with pytest.raises(ValueError, match="one length"):
        m4_indices(np.arange(3.0), np.arange(4.0), np.array([0, 1, 2]))


def _raster(fig: plt.Figure) -> np.ndarray:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    buf.seek(0)
    return plt.imread(buf)


def test_a_decimated_line_draws_the_pixels_of_the_whole_line() -> None:
    """A noisy 50 s signal of 250,001 points, drawn at the report's 120 dpi whole and after M4 (two renderings
    by Agg of the same axes): under 1 % of the pixels differ by more than a tenth of full scale, all of them
    where antialiased segments join (M4 is exact for a line one pixel wide drawn without antialiasing; measured
    here: 0.68 % at lw 0.6 on this noise, 0.015 % on the same signal without it), the decimated line keeps under
    3 % of its points, and its extremes are the whole line's.  A line with markers and a path whose x
    goes back and forth are left whole."""
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 50.0, 250_001)
    y = np.sin(3 * t) * np.exp(-t / 10) + 1e-2 * rng.normal(size=t.size)
    fig, ax = plt.subplots(figsize=(8, 3))
    (line,) = ax.plot(t, y, lw=0.6)
    (dots,) = ax.plot(t[::5000], y[::5000], "o", ms=2)
    theta = np.linspace(0, 20 * np.pi, 20_000)
    (path,) = ax.plot(25 + 20 * np.cos(theta), 0.5 * np.sin(theta), lw=0.4)
    fig.tight_layout()
    before = _raster(fig)
    assert decimate_lines(fig, 120) == 1
    after = _raster(fig)
    plt.close(fig)
    differ = np.any(np.abs(before - after) > 0.1, axis=2).mean()
    assert differ < 0.01, differ
    kept = np.asarray(line.get_ydata())
    assert kept.size < 0.03 * t.size and kept.max() == y.max() and kept.min() == y.min()
    assert np.asarray(dots.get_xdata()).size == t[::5000].size and np.asarray(path.get_xdata()).size == theta.size


def test_the_hover_texts_become_titles_and_an_unknown_id_is_refused() -> None:
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], "rx", gid="pt")
    tips = tip_boxes(ax, [(0.1, 0.4, 0.2, 0.6)], ["a cell"], "cell")
    buf = io.BytesIO()
    fig.savefig(buf, format="svg")
    plt.close(fig)
    root = ET.fromstring(add_tips(buf.getvalue(), {"pt": "a point", **tips}))
    groups = {g.get("id"): g for g in root.iter(f"{SVG}g")}
    for gid, text in (("pt", "a point"), ("cell-0", "a cell")):
        title = groups[gid].find(f"{SVG}title")
        assert title is not None and title.text == text and groups[gid].get("pointer-events") == "all"
    with pytest.raises(ValueError, match="no-such-id"):
        add_tips(buf.getvalue(), {"no-such-id": "x"})


def _figure() -> plt.Figure:
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.plot(np.linspace(0, 1, 10_000), np.sin(np.linspace(0, 40, 10_000)), gid="wave")
    ax.set_title("a figure")
    return fig


def test_save_figure_writes_the_same_png_with_or_without_the_svg_and_a_reproducible_svg(tmp_path: Path) -> None:
    """The PNG of a figure saved with the SVG equals, byte for byte, the PNG saved without it (the SVG is an
    addition); the same figure saved twice gives the same SVG bytes (no date, fixed ids); hover texts need the
    SVG; a tip for an id no artist has is refused."""
    a = save_figure(_figure(), tmp_path / "a.png")
    b = save_figure(_figure(), tmp_path / "b.png", svg=False)
    c = save_figure(_figure(), tmp_path / "c.png", tips={"wave": "a sine"})
    assert a.read_bytes() == b.read_bytes() == c.read_bytes()
    assert not (tmp_path / "b.svg").exists() and (tmp_path / "a.svg").is_file()
    save_figure(_figure(), tmp_path / "d.png")
    assert (tmp_path / "a.svg").read_bytes() == (tmp_path / "d.svg").read_bytes()
    assert b"<title>a sine</title>" in (tmp_path / "c.svg").read_bytes()
    with pytest.raises(ValueError, match="need the SVG"):
        save_figure(_figure(), tmp_path / "e.png", svg=False, tips={"wave": "x"})
    with pytest.raises(ValueError, match="nothing"):
        save_figure(_figure(), tmp_path / "f.png", tips={"nothing": "x"})


def test_a_pinned_legend_stays_where_best_placed_it() -> None:
    """A legend placed "best" (matplotlib's search), a figure legend and one anchored to a point, their boxes
    measured before and after pin_legends (two placements: the search's and the pinned fraction): within 0.5
    pixel; the "best" one no longer searches (its location is a pair); the one anchored to a point, which has
    nothing to search, is left as it is."""
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.plot(np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2, label="rising")
    ax.legend(loc="best")
    fig.legend(["figure's"], loc="upper left")
    fig.legend(["at a point"], loc="upper left", bbox_to_anchor=(0.1, 0.95))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = (ax.get_legend(), *fig.legends)
    before = [leg.get_window_extent(renderer).bounds for leg in legends]
    assert pin_legends(fig) == 2
    fig.canvas.draw()
    after = [leg.get_window_extent(renderer).bounds for leg in legends]
    plt.close(fig)
    assert np.allclose(before, after, atol=0.5), (before, after)
    assert isinstance(ax.get_legend()._loc, tuple)
