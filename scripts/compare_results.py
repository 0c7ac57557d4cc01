#!/usr/bin/env python3
"""Compare two reports' results.json key by key: every verdict and every number, timings and paths excluded.

    python scripts/compare_results.py BASE/results.json NEW/results.json

Prints each key whose value differs (and the keys only one of them has) and exits 1 if any value differs; keys
only one side has are listed but are not differences of a value.  Excluded: wall and compile times, real-time
factors, dates, the Python and platform strings, file paths and figure file lists, and the process's cache
statistics.
"""

from __future__ import annotations

import json
import math
import re
import sys
from typing import Any

EXCLUDED = re.compile(
    r"(wall|_time_s$|time_s$|seconds|real_time_factor|rtf_|generated_utc|python|platform|^generator|path|"
    r"figures?$|library|compile|cache|timing|jobs|_s_per_|elapsed|\.out$|urdf$)",
    re.IGNORECASE,
)


def flatten(x: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(x, dict):
        out: dict[str, Any] = {}
        for k, v in x.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(x, list):
        out = {}
        for i, v in enumerate(x):
            key = v.get("id") if isinstance(v, dict) and "id" in v else i
            out.update(flatten(v, f"{prefix}[{key}]"))
        return out
    return {prefix: x}


def same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    base, new = (flatten(json.load(open(p, encoding="utf-8"))) for p in argv[1:])
    keep = lambda d: {k: v for k, v in d.items() if not any(EXCLUDED.search(part) for part in k.split("."))}  # noqa: E731
    base, new = keep(base), keep(new)
    differ = [k for k in sorted(set(base) & set(new)) if not same(base[k], new[k])]
    for k in differ:
        print(f"differs  {k}: {base[k]!r} -> {new[k]!r}")
    for k in sorted(set(new) - set(base)):
        print(f"added    {k}: {new[k]!r}")
    for k in sorted(set(base) - set(new)):
        print(f"removed  {k}: {base[k]!r}")
    print(
        f"{len(set(base) & set(new))} keys compared, {len(differ)} differ, {len(set(new) - set(base))} added, "
        f"{len(set(base) - set(new))} removed"
    )
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
