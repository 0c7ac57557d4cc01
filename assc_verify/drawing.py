"""What every figure of the library shares: the Agg backend (nothing needs a display), the floor of log axes, and
the saving, as a PNG and, for line plots, as an SVG that the report's web page shows and that can carry texts a
reader sees on hover.

The SVG is matplotlib's own (its SVG backend, text as paths, so it needs no font), written after the PNG from the
same figure with three changes:

- **Long lines decimated by M4.** A line of many more points than the picture has columns (a 50 s run at every
  integration step of 2e-4 s has 250,001) would make an SVG of megabytes.  In each column of half a pixel of the
  PNG, M4 keeps the first, the last, the lowest and the highest point, in their order (the M4 aggregation of
  Jugel et al., VLDB 2014): no peak is lost, and the line drawn through them covers the pixels of the whole line
  at that resolution but where antialiased segments join (under 1 % of a noisy line's picture differs by more
  than a tenth of full scale: ``tests/test_drawing.py``).  Lines with markers, steps or non-finite points, and
  lines whose x is not monotone (a path in the workspace), are kept whole.  Matplotlib's path simplification
  keeps every point of a noisy line, and no library we know decimates a line already drawn, so this is written
  here (about twenty lines).  The report's runs are logged more sparsely than that, so today none of its lines
  needs it; a user's figure of a finely logged run does.
- **Legends where the PNG has them.** A legend placed "best" is placed again by every save, a search that is a
  third of an SVG's time; each legend is pinned where the PNG's drawing put it before the SVG is drawn.
- **Hover texts.** ``tips`` maps an artist's ``gid`` (``artist.set_gid``) to a text; the text becomes the SVG
  ``<title>`` of that artist's group, which a browser shows as the element's tooltip.  This is the recipe of
  matplotlib's own SVG tooltip example, done with the standard library's ElementTree.

The SVG is reproducible: no date in its metadata and a fixed salt for matplotlib's element ids.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

LOG_FLOOR = 1e-20
"""Where exact zeros are drawn on log axes."""

COLUMNS_PER_PIXEL = 2
"""M4 keeps four points per column of 1/COLUMNS_PER_PIXEL pixel of the PNG."""

NAMESPACES = {
    "": "http://www.w3.org/2000/svg",
    "xlink": "http://www.w3.org/1999/xlink",
    "dc": "http://purl.org/dc/elements/1.1/",
    "cc": "http://creativecommons.org/ns#",
    "rdf": "http://www.w3.org/1999/02/22-rdf-syntax-ns#",
}
"""The namespaces of matplotlib's SVG, kept under their own prefixes when the tips are added."""


def m4_indices(x: np.ndarray, y: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The indices M4 keeps (module docstring): in each run of equal ``columns`` (non-decreasing integers, one
    per point), the first, the last, the lowest ``y`` and the highest ``y``; sorted, without repeats.  ``x`` is
    only checked to have ``y``'s length."""
    x, y, columns = np.asarray(x), np.asarray(y), np.asarray(columns)
    if not (x.shape == y.shape == columns.shape) or x.ndim != 1:
        raise ValueError(f"x, y and columns must be 1-D of one length; got {x.shape}, {y.shape}, {columns.shape}")
    if y.size == 0:
        return np.zeros(0, dtype=int)
    if np.any(np.diff(columns) < 0):
        raise ValueError("columns must be non-decreasing (x monotone)")
    starts = np.flatnonzero(np.r_[True, np.diff(columns) != 0])
    ends = np.r_[starts[1:], y.size] - 1
    order = np.lexsort((y, columns))  # by column, then by y: a column's lowest first, its highest last
    return np.unique(np.r_[starts, ends, order[starts], order[ends]])


def decimate_lines(fig: plt.Figure, dpi: float) -> int:
    """Replace, in place, the data of every long line of ``fig`` by the points M4 keeps at ``dpi`` (module
    docstring); the number of lines decimated."""
    done = 0
    scale = dpi / fig.dpi * COLUMNS_PER_PIXEL
    for ax in fig.axes:
        for line in ax.get_lines():
            x = np.asarray(line.get_xdata(orig=False), dtype=float)
            y = np.asarray(line.get_ydata(orig=False), dtype=float)
            if x.size < 16 or x.shape != y.shape or line.get_marker() not in (None, "", "None", " "):
                continue
            if line.get_drawstyle() != "default":
                continue
            xy = line.get_transform().transform(np.column_stack([x, y]))
            if not np.all(np.isfinite(xy)):
                continue
            dx = np.diff(xy[:, 0])
            if np.any(dx < 0):
                if np.all(dx <= 0):  # x decreasing: columns counted from the right
                    xy = xy[::-1]
                    x, y = x[::-1], y[::-1]
                else:
                    continue
            columns = np.floor((xy[:, 0] - xy[0, 0]) * scale).astype(np.int64)
            if x.size <= 4 * (columns[-1] + 1):
                continue
            keep = m4_indices(xy[:, 0], xy[:, 1], columns)
            line.set_data(x[keep], y[keep])
            done += 1
    return done


def pin_legends(fig: plt.Figure) -> int:
    """Fix every legend of ``fig`` where it was last drawn (its lower-left corner, as a fraction of the box it is
    anchored to), so that the next save does not search for a "best" place again; the number pinned.  A legend
    anchored to a point (a box of no size) is left as it is: its place is the point's."""
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    renderer = canvas.get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes)]
    pinned = 0
    for leg in legends:
        if leg is None:
            continue
        box, anchor = leg.get_window_extent(renderer), leg.get_bbox_to_anchor()
        if anchor.width <= 0 or anchor.height <= 0:
            continue
        leg.set_loc(((box.x0 - anchor.x0) / anchor.width, (box.y0 - anchor.y0) / anchor.height))
        pinned += 1
    return pinned


def add_tips(svg: bytes, tips: dict[str, str]) -> bytes:
    """``svg`` with each text of ``tips`` as the ``<title>`` of the element whose id is its key (module
    docstring), and that element answering the pointer over its whole area (``pointer-events="all"``: an
    unfilled cell or box has a tip too); ValueError naming a key no element has."""
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    root, ids = ET.XMLID(svg)
    missing = sorted(set(tips) - set(ids))
    if missing:
        raise ValueError(f"no element of the figure has the id(s) {', '.join(missing[:5])}")
    for gid, text in tips.items():
        title = ET.Element(f"{{{NAMESPACES['']}}}title")
        title.text = text
        ids[gid].insert(0, title)
        ids[gid].set("pointer-events", "all")
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def tip_boxes(
    ax: plt.Axes, boxes: Sequence[tuple[float, float, float, float]], texts: Sequence[str], prefix: str
) -> dict[str, str]:
    """Invisible boxes (x0, x1, y0, y1) over ``ax`` that carry ``texts`` as hover texts in the SVG (they draw
    nothing and move neither the axes' limits nor the layout); gid -> text."""
    tips = {}
    for k, ((x0, x1, y0, y1), text) in enumerate(zip(boxes, texts, strict=True)):
        gid = f"{prefix}-{k}"
        r = Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="none", edgecolor="none", gid=gid)
        r.set_in_layout(False)
        ax.add_artist(r)
        tips[gid] = text
    return tips


def save_figure(
    fig: plt.Figure, path: Path, *, dpi: float = 120, svg: bool = True, tips: dict[str, str] | None = None
) -> Path:
    """Lay the figure out, write it to ``path`` (PNG at ``dpi``) and, with ``svg``, beside it as ``.svg`` (its
    long lines decimated, the ``tips`` as hover texts: module docstring); close it and return the PNG's path.

    Raises:
        ValueError: ``tips`` without ``svg``, or a tip whose id no artist of the figure has.
    """
    if tips and not svg:
        raise ValueError("hover texts (tips) need the SVG (svg=True)")
    try:
        fig.tight_layout()
        fig.savefig(path, dpi=dpi)
        if svg:
            pin_legends(fig)
            decimate_lines(fig, dpi)
            buf = io.BytesIO()
            with matplotlib.rc_context({"svg.hashsalt": "assc-verify", "svg.fonttype": "path"}):
                fig.savefig(buf, format="svg", metadata={"Date": None})
            data = buf.getvalue()
            Path(path).with_suffix(".svg").write_bytes(add_tips(data, tips) if tips else data)
    finally:
        plt.close(fig)
    return path


__all__ = ["LOG_FLOOR", "add_tips", "decimate_lines", "m4_indices", "pin_legends", "plt", "save_figure", "tip_boxes"]
