"""Time the parameter validation and the audit of the largest robot in example-robot-data.

python benchmarks/bench_params.py
"""

from __future__ import annotations

import time

from _targets import target_line

from assc_verify.model.audit import audit_urdf
from assc_verify.model.urdf_io import example_robot_data_dir
from assc_verify.robots.scorbot.validate import validate_params


def main() -> None:
    t = time.perf_counter()
    d = validate_params()
    wall = time.perf_counter() - t
    print(
        f"validate-params: {wall:.2f} s (envelope realisable: {d['envelope_feasible']}, "
        f"smallest envelope x{d['smallest_envelope'].get('scale')})"
    )
    print(target_line("validate-params", wall, 3.0, "s"))
    files = sorted(example_robot_data_dir().rglob("*.urdf"), key=lambda f: f.stat().st_size)
    largest = files[-1]
    t = time.perf_counter()
    res = audit_urdf(largest)
    print(
        f"audit of the largest file, {largest.name} ({largest.stat().st_size / 1e3:.0f} kB): "
        f"{time.perf_counter() - t:.2f} s, {len(res.links)} links, {res.n_inconsistent} inconsistent, "
        f"parsers {res.parsers}, skew holds {res.skew_holds}"
    )
    t = time.perf_counter()
    n = 0
    for f in files:
        try:
            audit_urdf(f)
            n += 1
        except Exception as exc:  # noqa: BLE001 - report and go on
            print(f"  {f.name}: {exc}")
    print(f"audit of all {len(files)} example-robot-data URDFs: {time.perf_counter() - t:.1f} s ({n} audited)")


if __name__ == "__main__":
    main()
