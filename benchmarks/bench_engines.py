"""Time both simulation engines and their compile step.

    python benchmarks/bench_engines.py [--controller assc] [--reference-duration 2] [--repeat 5]

Prints, for the paper's 50 s scenario on the fast engine: compile time on first
use (and whether it came from the disk cache); the run time of a scenario's
first run in a process (its reference tables computed on a second thread, one
block ahead of the loop) and of later runs (the tables kept and reused, as for
other seeds, laws and loads); the real-time factor; and the reference engine's
real-time factor over a shorter run.  Target: the 50 s ASSC scenario in at most
0.25 s of run time.

It also estimates the floor of the fast engine: the operations of one RK4 step of the loop (counted in
CasADi's instruction list, by kind), each priced at this machine's measured cost of its kind in compiled
CasADi code (kernels of independent chains of multiply-adds, divisions, sines, cosines, exponentials and
square roots, less the cost of the call), times the steps of the run.  The sine and the cosine of one
value count as one call to sincos, as the compiler emits them; the fuzzy table's lookups count as one
operation each (an underestimate).  A ratio near 1 means the time is the arithmetic itself: only fewer
operations per step would make the run faster.  The reference table's operations per step are priced
the same way and printed apart: they run on the second thread, or not at all when the tables are reused.
"""

from __future__ import annotations

import argparse
import statistics
import time

import casadi as ca
import numpy as np
from _targets import target_line

from assc_verify.compiled import FLAGS, cache_dir, compile_function
from assc_verify.control import make_controller
from assc_verify.robots.scorbot.reference import CircleIK
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario, tables
from assc_verify.simulation.compiled_engine import compiled_engine, run_compiled, step_functions
from assc_verify.simulation.reference import run_reference
from assc_verify.simulation.tables import reference_step_function

_KINDS = {"OP_SIN": ca.sin, "OP_COS": ca.cos, "OP_EXP": ca.exp, "OP_SQRT": ca.sqrt}


def _per_call(f, x: np.ndarray, calls: int = 300) -> float:  # noqa: ANN001
    f(x)
    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(calls):
            f(x)
        best = min(best, (time.perf_counter() - t) / calls)
    return best


def _cost_per_op(kind: str, lanes: int = 4096, rounds: int = 8, arith: float = 0.0) -> float:
    """Seconds per operation of one kind in compiled CasADi code on this machine: a kernel of ``lanes``
    independent short chains of ``rounds`` operations (the processor overlaps neighbouring chains, as it
    overlaps the independent operations of a step), less the cost of calling an empty kernel of that size.
    ``arith``: the cost of one arithmetic operation, which the sincos kernel's own two are priced at."""
    x = ca.SX.sym("x", lanes)
    y = x
    for _ in range(rounds):
        if kind == "OP_SINCOS":
            y = ca.sin(y) * 0.5 + ca.cos(y)  # the compiler computes both with one call to sincos
        elif kind in _KINDS:
            y = _KINDS[kind](y)
        elif kind == "OP_DIV":
            y = 1.0 / (y + 1.0)  # an addition per division: priced as one division (a slight overestimate)
        else:
            y = y * 0.999 + 0.001  # a multiplication and an addition
    v = np.linspace(0.1, 0.9, lanes)
    # one operation at a time, as in the straight-line code of a step: the lanes would otherwise be
    # computed four to a vector instruction, which the step's code cannot do
    flags = (*FLAGS, "-fno-tree-vectorize")
    work = compile_function(ca.Function(f"bench_{kind.lower()}_{rounds}", [x], [y]), flags=flags).function
    empty = compile_function(ca.Function(f"bench_empty_{lanes}", [x], [2 * x]), flags=flags).function
    ops = lanes * rounds * (2 if kind == "OP_ARITH" else 1)
    spent = _per_call(work, v) - _per_call(empty, v)
    if kind == "OP_SINCOS":  # less its multiplication and addition
        spent -= lanes * rounds * 2 * arith
    return max(spent, 0.0) / ops


def _floor(step: ca.Function, steps: int) -> tuple[float, int, dict[str, int], dict[str, float]]:
    """(floor [s], operations per RK4 step, count by kind, cost by kind [s]): the operations of one step
    (the compiled loop's, or its reference table's), each priced at this machine's measured cost of its
    kind, times the steps."""
    names = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
    free = {"OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER"}
    counts: dict[str, int] = {}
    writer: dict[int, int] = {}  # work register -> the instruction whose value it holds
    trig: dict[int, set[str]] = {}  # the value a sine or cosine is taken of -> which of the two
    for k in range(step.n_instructions()):
        name = names.get(step.instruction_id(k), "other")
        if name in ("OP_SIN", "OP_COS"):
            trig.setdefault(writer.get(step.instruction_input(k)[0], -1 - k), set()).add(name)
        elif name not in free:
            counts[name] = counts.get(name, 0) + 1
        for r in step.instruction_output(k):
            writer[r] = k
    # the compiler's sincos pass computes the sine and the cosine of one value with one call, once
    for kinds in trig.values():
        key = "OP_SINCOS" if len(kinds) == 2 else next(iter(kinds))
        counts[key] = counts.get(key, 0) + 1
    cost = {"OP_ARITH": _cost_per_op("OP_ARITH"), "OP_DIV": _cost_per_op("OP_DIV")}
    cost.update({k: _cost_per_op(k, arith=cost["OP_ARITH"]) for k in (*_KINDS, "OP_SINCOS") if counts.get(k)})
    # atan2 and acos (a few per step) are priced as two sines each; everything else as arithmetic
    two_sines = 2 * (cost["OP_SIN"] if "OP_SIN" in cost else _cost_per_op("OP_SIN"))
    price = {**cost, "OP_ATAN2": two_sines, "OP_ACOS": two_sines}
    per_step = sum(n * price.get(k, cost["OP_ARITH"]) for k, n in counts.items())
    return per_step * steps, sum(counts.values()), counts, cost


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="assc")
    ap.add_argument("--reference-duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    c = make_controller(args.controller)
    sc = Scenario()
    t = time.perf_counter()
    robot = scorbot()
    eng = compiled_engine(c, robot.dynamics, sc.steps_per_log)
    build = time.perf_counter() - t
    print(f"compiled-code cache: {cache_dir()}")
    cc = eng.block.compile_time_s
    print(
        f"fast engine build: {build:.2f} s (of which C compilation {cc:.2f} s, library from cache: {eng.block.cached})"
    )
    first, later = [], []
    for _ in range(args.repeat):
        tables._TABLES.clear()  # the scenario's first run in this process: its reference computed alongside
        first.append(run_compiled(c, sc, robot).wall_time_s)
        r = run_compiled(c, sc, robot)  # a later run: the tables reused
        later.append(r.wall_time_s)
    w1, w = statistics.median(first), statistics.median(later)
    print(
        f"fast engine, {sc.duration:g} s at step {sc.step:g} s, median over {args.repeat} runs each: the scenario's"
        f" first run {w1:.3f} s (reference tables computed on a second thread), later runs {w:.3f} s"
        f" ({r.info['reference_blocks_reused']} blocks of tables reused); real-time factor {sc.duration / w:.1f}"
    )
    t = time.perf_counter()
    run_reference(c, Scenario(duration=args.reference_duration), robot=scorbot())
    wr = time.perf_counter() - t
    rtf = args.reference_duration / wr
    print(f"reference engine, {args.reference_duration:g} s: {wr:.2f} s, real-time factor {rtf:.3f}")
    print(f"  (50 s would take about {50 / rtf:.0f} s)")
    steps = int(round(sc.duration / sc.step))
    step, _, _, _ = step_functions(c, robot.dynamics)
    floor, ops, counts, cost = _floor(step, steps)
    top = ", ".join(f"{k[3:].lower()} {n}" for k, n in sorted(counts.items(), key=lambda kv: -kv[1])[:8])
    costs = ", ".join(f"{k[3:].lower()} {v * 1e9:.2f}" for k, v in cost.items())
    print(f"floor: {ops} operations per RK4 step of the loop ({top}, ...); measured ns per operation: {costs}; "
          f"priced x {steps:,} steps = {floor:.3f} s; later runs take {w / floor:.2f} x that")  # fmt: skip
    ref_floor, ref_ops, _, _ = _floor(
        reference_step_function(CircleIK(robot.task, robot.dynamics.params).function()), steps
    )
    print(f"  the reference table: {ref_ops} operations per step, priced {ref_floor:.3f} s per run, "
          "on the second thread (first run) or not at all (later runs)")  # fmt: skip
    print(target_line(f"fast engine, {sc.duration:g} s {args.controller} run, first", w1, 0.25, "s"))
    print(target_line(f"fast engine, {sc.duration:g} s {args.controller} run, later", w, 0.25, "s"))


if __name__ == "__main__":
    main()
