"""Time both simulation engines and their compile step.

    python benchmarks/bench_engines.py [--controller assc] [--reference-duration 2]

Prints, for the paper's 50 s scenario on the fast engine: compile time on first
use (and whether it came from the disk cache), run time, real-time factor; and
the reference engine's real-time factor over a shorter run.  Target: the 50 s
ASSC scenario in at most 0.25 s of run time.

It also estimates the floor of the fast engine: the operations of one compiled RK4 step (counted in
CasADi's instruction list, by kind), each kind priced at this machine's measured cost per operation
(compiled kernels of independent multiply-adds, divisions and each transcendental function), times the
steps of the run.  The ratio of the run time to that floor says how much a faster formulation of the
same arithmetic could still gain.
"""

from __future__ import annotations

import argparse
import statistics
import time

import casadi as ca
import numpy as np
from _targets import target_line

from assc_verify.compiled import cache_dir, compile_function
from assc_verify.control import make_controller
from assc_verify.simulation import Scenario
from assc_verify.simulation.fast import fast_engine, run_fast, step_functions
from assc_verify.simulation.reference import run_reference

_KINDS = {
    "OP_SIN": ca.sin,
    "OP_COS": ca.cos,
    "OP_EXP": ca.exp,
    "OP_SQRT": ca.sqrt,
    "OP_ATAN2": None,
    "OP_ACOS": None,
    "OP_DIV": None,
}


def _cost_per_op(kind: str, lanes: int = 64, rounds: int = 50, calls: int = 400) -> float:
    """Seconds per operation of one kind in compiled code (independent lanes, so latency is hidden)."""
    x = ca.SX.sym("x", lanes)
    y = x
    for _ in range(rounds):
        if kind == "OP_ATAN2":
            y = ca.atan2(y, 1.5)
        elif kind == "OP_ACOS":
            y = ca.acos(0.5 * y)
        elif kind == "OP_DIV":
            y = 1.0 / (y + 2.0)  # an add per division: priced as one division (slight overestimate)
        elif kind in _KINDS:
            y = _KINDS[kind](y)
        else:
            y = y * 0.999 + 0.001  # two arithmetic operations
    f = compile_function(ca.Function(f"bench_{kind.lower()}", [x], [y])).function
    v = np.linspace(0.1, 0.9, lanes)
    f(v)
    t = time.perf_counter()
    for _ in range(calls):
        f(v)
    per_call = (time.perf_counter() - t) / calls
    ops = lanes * rounds * (2 if kind == "OP_ARITH" else 1)
    return per_call / ops


def _floor(controller_name: str, steps: int) -> tuple[float, int, dict[str, int]]:
    """(floor [s], operations per RK4 step, count by kind) for ``steps`` RK4 steps of the law."""
    step, _, _, _ = step_functions(make_controller(controller_name))
    names = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
    free = {"OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER"}
    counts: dict[str, int] = {}
    for k in range(step.n_instructions()):
        name = names.get(step.instruction_id(k), "other")
        if name not in free:
            counts[name] = counts.get(name, 0) + 1
    arith = _cost_per_op("OP_ARITH")
    priced = {k: _cost_per_op(k) for k in _KINDS if counts.get(k)}
    per_step = sum(n * priced.get(k, arith) for k, n in counts.items())
    return per_step * steps, sum(counts.values()), counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="assc")
    ap.add_argument("--reference-duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    c = make_controller(args.controller)
    sc = Scenario()
    t = time.perf_counter()
    eng = fast_engine(c, sc.steps_per_log)
    build = time.perf_counter() - t
    print(f"compiled-code cache: {cache_dir()}")
    cc = eng.block.compile_time_s + eng.single.compile_time_s
    print(
        f"fast engine build: {build:.2f} s (of which C compilation {cc:.2f} s, library from cache: {eng.block.cached})"
    )
    walls = []
    for _ in range(args.repeat):
        r = run_fast(c, sc)
        walls.append(r.wall_time_s)
    w = statistics.median(walls)
    print(
        f"fast engine, {sc.duration:g} s at step {sc.step:g} s: median {w:.3f} s over {args.repeat} runs,"
        f" real-time factor {sc.duration / w:.1f}"
    )
    t = time.perf_counter()
    run_reference(c, Scenario(duration=args.reference_duration))
    wr = time.perf_counter() - t
    rtf = args.reference_duration / wr
    print(f"reference engine, {args.reference_duration:g} s: {wr:.2f} s, real-time factor {rtf:.3f}")
    print(f"  (50 s would take about {50 / rtf:.0f} s)")
    steps = int(round(sc.duration / sc.step))
    floor, ops, counts = _floor(args.controller, steps)
    top = ", ".join(f"{k[3:].lower()} {n}" for k, n in sorted(counts.items(), key=lambda kv: -kv[1])[:8])
    print(f"floor estimate: {ops} operations per RK4 step ({top}, ...) x {steps:,} steps at this machine's "
          f"measured cost per operation = {floor:.3f} s; the run takes {w / floor:.1f} x the floor")  # fmt: skip
    print(target_line(f"fast engine, {sc.duration:g} s {args.controller} run", w, 0.25, "s"))


if __name__ == "__main__":
    main()
