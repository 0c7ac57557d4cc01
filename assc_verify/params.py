"""Parameter bundles with units and provenance.

Every number the library uses is a field of a frozen dataclass below.  Each
field's metadata gives its unit, its provenance (one of
:data:`PROVENANCES`) and where it comes from.  :func:`parameter_rows` turns
any bundle into table rows for the report, and :func:`assumed_rows` lists the
values that are assumed rather than taken from a source.

Provenance tags:
    ``paper``    the paper (Nguyen Duc and Vu Viet, IJECE 14(3), 2024), with
                 the equation or section.
    ``liu2017``  J. Liu, *Intelligent control design and MATLAB simulation*,
                 Springer 2017 (the paper's reference [12]).
    ``manual``   Scorbot-ER documentation (specification tables).
    ``assumed``  chosen by this library where no source gives the value.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from assc_verify.errors import ParameterError

PROVENANCES = ("paper", "liu2017", "manual", "assumed")
SCALES = ("linear", "log")


@dataclass(frozen=True)
class Plausible:
    """The range an assumed value could plausibly take, with the reason for it.

    Attributes:
        low, high: the ends of the range, in the field's unit (``low <= default <= high``).
        scale: ``"linear"`` or ``"log"`` (a log range samples ratios evenly; needs ``low > 0``).
        reason: one line on why these ends.
        swept: False for a numerical setting of the computation (a step, a sample count) rather than a
            reading of the paper; its range is stated but the robustness sweep leaves it at its default.
    """

    low: float
    high: float
    scale: str
    reason: str
    swept: bool = True

    def check(self, name: str, default: float) -> None:
        """Refuse a range that is empty, not finite, on a log scale through zero, or that excludes the default."""
        if self.scale not in SCALES:
            raise ParameterError(name, self.scale, f"scale must be one of {', '.join(SCALES)}")
        if not (math.isfinite(self.low) and math.isfinite(self.high)) or not self.low < self.high:
            raise ParameterError(name, (self.low, self.high), "a plausible range needs finite low < high")
        if self.scale == "log" and self.low <= 0:
            raise ParameterError(name, self.low, "a log-scale range needs low > 0")
        if not self.low <= default <= self.high:
            raise ParameterError(
                name, default, f"the default lies outside its plausible range [{self.low:g}, {self.high:g}]"
            )


def param_field(
    default: float,
    unit: str,
    provenance: str,
    source: str,
    doc: str,
    *,
    positive: bool = True,
    plausible: Plausible | None = None,
    what_if: Plausible | None = None,
) -> Any:
    """A dataclass field with unit, provenance, source and description in its metadata.

    An ``assumed`` value must carry its ``plausible`` range; it is checked here, where the value is
    declared, so a range cannot drift from its default.  A value the paper states may carry a ``what_if``
    range: not a doubt about the value, but how far the flip-point search may move it to find what it would
    take for a claim to flip (:func:`assc_verify.claims.assumptions.stated_values`); no sweep varies it.
    """
    if provenance not in PROVENANCES:  # pragma: no cover - programming error
        raise ValueError(provenance)
    if provenance == "assumed" and plausible is None:  # pragma: no cover - programming error
        raise ValueError(f"an assumed value ({doc}) needs a plausible range")
    if plausible is not None:
        plausible.check(doc, float(default))
    if what_if is not None:
        if provenance != "paper":  # pragma: no cover - programming error
            raise ValueError(f"a what-if range ({doc}) is for a value the paper states")
        what_if.check(doc, float(default))
    return field(
        default=default,
        metadata={
            "unit": unit,
            "provenance": provenance,
            "source": source,
            "doc": doc,
            "positive": positive,
            "plausible": plausible,
            "what_if": what_if,
        },
    )


def printed_precision(value: float) -> tuple[float, float]:
    """The interval a number printed as ``value`` stands for: plus or minus half a unit of its last digit.

    ``0.006`` -> (0.0055, 0.0065); ``0.52`` -> (0.515, 0.525); ``2`` -> (1.5, 2.5).
    """
    text = repr(float(value))
    if "e" in text or "E" in text:
        mantissa, exp = text.lower().split("e")
        decimals = len(mantissa.split(".")[1].rstrip("0")) if "." in mantissa else 0
        half = 0.5 * 10.0 ** (int(exp) - decimals)
    else:
        frac = text.split(".")[1].rstrip("0") if "." in text else ""
        half = 0.5 * 10.0 ** (-len(frac))
    return float(value) - half, float(value) + half


def validate_bundle(bundle: Any) -> None:
    """Reject non-finite values, and non-positive ones where a field must be > 0."""
    for f in dataclasses.fields(bundle):
        value = getattr(bundle, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f.name, value, "must be a real number")
        if not math.isfinite(value):
            raise ParameterError(f.name, value, "must be finite")
        if f.metadata.get("positive", False) and value <= 0.0:
            raise ParameterError(f.name, value, f"must be > 0 [{f.metadata['unit']}]")


def parameter_rows(bundle: Any, group: str) -> list[dict[str, Any]]:
    """Rows describing every field of a parameter bundle.

    Args:
        bundle: a frozen parameter dataclass instance.
        group: a label for the table (e.g. ``"model"``).

    Returns:
        One dict per field with ``group``, ``name``, ``value``, ``unit``,
        ``provenance``, ``source`` and ``description``; an assumed value adds
        its plausible range (``plausible_low``, ``plausible_high``,
        ``plausible_scale``, ``plausible_reason``) and whether a sweep varies it (``swept``).
    """
    rows = []
    for f in dataclasses.fields(bundle):
        if "unit" not in f.metadata:  # options without a unit (names, seeds, flags) are not parameters
            continue
        rows.append(
            {
                "group": group,
                "name": f.name,
                "value": float(getattr(bundle, f.name)),
                "unit": f.metadata["unit"],
                "provenance": f.metadata["provenance"],
                "source": f.metadata["source"],
                "description": f.metadata["doc"],
            }
        )
        pl = f.metadata.get("plausible")
        if pl is not None:
            rows[-1].update(
                plausible_low=pl.low,
                plausible_high=pl.high,
                plausible_scale=pl.scale,
                plausible_reason=pl.reason,
                swept=pl.swept,
            )
    return rows


def assumed_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows whose provenance is ``assumed``."""
    return [r for r in rows if r["provenance"] == "assumed"]


# ---------------------------------------------------------------------------------------------------------------
# the registry of parameter bundles
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bundle:
    """A parameter bundle as the assumptions list, the report's parameter table and the robustness ranges read it.

    Attributes:
        prefix: the bundle's name in an assumption's name (``asc`` in ``asc.beta0``).
        cls: the frozen dataclass; its default instance holds the values the report uses.
        title: its group in the report's parameter table.
        rank: its place in the table and the assumptions list (ascending).
        table: a group of the parameter table.
        assumptions: its assumed fields are assumptions a sweep may vary.
    """

    prefix: str
    cls: type
    title: str
    rank: int
    table: bool = True
    assumptions: bool = True


_BUNDLES: dict[str, Bundle] = {}


def register_bundle(
    prefix: str, cls: type, title: str, *, rank: int, table: bool = True, assumptions: bool = True
) -> None:
    """Declare a parameter bundle; the module that defines the bundle calls this once, beside the class.

    Raises:
        ValueError: another class registered under ``prefix``, or a class without unit metadata.
    """
    if not dataclasses.is_dataclass(cls) or not any("unit" in f.metadata for f in dataclasses.fields(cls)):
        raise ValueError(f"bundle {prefix!r}: {cls!r} is not a parameter dataclass (no field has a unit)")
    old = _BUNDLES.get(prefix)
    if old is not None and old.cls is not cls:
        raise ValueError(f"bundle {prefix!r} is {old.cls.__qualname__} already; {cls.__qualname__} cannot take it")
    _BUNDLES[prefix] = Bundle(prefix, cls, title, rank, table, assumptions)


def registered_bundles(*, table: bool | None = None, assumptions: bool | None = None) -> list[Bundle]:
    """The registered bundles in rank order, optionally only the table's or only the assumptions'.

    Only the bundles of modules already imported are registered; the claims layer imports the modules that
    declare the paper's (:func:`assc_verify.claims.assumptions.bundles`).
    """
    out = sorted(_BUNDLES.values(), key=lambda b: (b.rank, b.prefix))
    if table is not None:
        out = [b for b in out if b.table == table]
    if assumptions is not None:
        out = [b for b in out if b.assumptions == assumptions]
    return out
