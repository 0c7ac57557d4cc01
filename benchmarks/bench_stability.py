"""Time the stability verification: dL/dt evaluations per second, and the property suite under each profile.

    python benchmarks/bench_stability.py [--states 200000] [--profiles ci,thorough]

Target: at least 1,000,000 states per second for the vectorised exact dL/dt.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _targets import target_line

from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.stability import ClosedLoop, uub_constants


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=100_000)
    ap.add_argument("--profiles", default="ci")
    args = ap.parse_args()
    t = time.perf_counter()
    loop = ClosedLoop(robot=scorbot())
    build = time.perf_counter() - t
    c = uub_constants(loop)
    n = args.states
    rng = np.random.default_rng(0)
    t_, e, de = rng.uniform(0, 50, n), rng.uniform(-0.02, 0.02, (n, 3)), rng.uniform(-0.2, 0.2, (n, 3))
    W_hat = c.W_array + rng.normal(size=(n, 21))
    tau_d = rng.uniform(-0.5, 0.5, (n, 3))
    loop.lyapunov(t_[:10], e[:10], de[:10], W_hat[:10], tau_d[:10], c.W_array)
    loop.lyapunov(t_, e, de, W_hat, tau_d, c.W_array)  # builds the map for n
    t = time.perf_counter()
    loop.lyapunov(t_, e, de, W_hat, tau_d, c.W_array)
    dt = time.perf_counter() - t
    got = loop.lyapunov(t_, e, de, W_hat, tau_d, c.W_array)
    # cross-check: CasADi's own Python call of the same map (NumPy -> DM -> NumPy), the way it was evaluated
    # before the library bound NumPy memory to the compiled function
    m = min(n, 2000)
    t = time.perf_counter()
    ref = loop._lean.function.map(m)(
        t_[:m].reshape(1, -1), e[:m].T, de[:m].T, W_hat[:m].T, tau_d[:m].T, np.tile(c.W_array, (m, 1)).T, -1.0, 0.0
    )
    dt_ref = time.perf_counter() - t
    worst = max(
        float(np.max(np.abs(np.asarray(r).ravel() - got[k][:m])))
        for k, r in zip(("L", "dLdt", "s_norm", "Wt_norm"), ref, strict=True)
    )
    print(f"closed loop build (compile or cache): {build:.2f} s")
    print(f"exact dL/dt: {n} states in {dt:.3f} s")
    print(f"  against CasADi's own call with conversions ({m / dt_ref:.3g} states/s): largest difference {worst:.1e}")
    print(target_line("exact dL/dt", n / dt, 1_000_000, "states/s", at_least=True))
    tests = Path(__file__).resolve().parents[1] / "tests" / "test_stability.py"
    for profile in args.profiles.split(","):
        env = {**os.environ, "HYPOTHESIS_PROFILE": profile}
        t = time.perf_counter()
        res = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", str(tests)], env=env, capture_output=True, text=True
        )
        tail = res.stdout.strip().splitlines()[-1] if res.stdout.strip() else res.stderr.strip()[-200:]
        print(f"property suite, profile {profile}: {time.perf_counter() - t:.1f} s ({tail})")


if __name__ == "__main__":
    main()
