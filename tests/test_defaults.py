"""The default numbers are the ones their sources give: the paper's Sec. 3.1, and for assumed
values docs/assumptions.md.

Every other test of a control law takes its gains from the gain bundle, so a wrong default would
pass them all. This file is the second source: the printed values copied from the paper and the
documented assumptions, compared with the bundles the library builds by default.
"""

from __future__ import annotations

import dataclasses

import pytest

from assc_verify.control import BUILT_IN, make_controller
from assc_verify.control.laws import ASCGains, ASSCGains, CTCGains, PDGGains, SMCGains
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.simulation import Scenario

# Sec. 3.1: L1 = I, L2 = 5 I, K = 25 I, k = 0.01, K1 = 1, K2 = 0.5, b_j = 10; F is not given (assumed 10)
PAPER_ASSC = {"L1": 1.0, "L2": 5.0, "K": 25.0, "k": 0.01, "K1": 1.0, "K2": 0.5, "b": 10.0, "F": 10.0}
# ASC "chosen similarly": ASSC's L2, K, k, b, F; beta0 = K2 (docs/assumptions.md#asc)
PAPER_ASC = {"L2": 5.0, "K": 25.0, "k": 0.01, "b": 10.0, "F": 10.0, "beta0": 0.5}
# docs/assumptions.md#baselines
DOC_CTC = {"Kp": 100.0, "Kd": 20.0}
DOC_PDG = {"Kp": 5.0, "Kd": 1.0}
DOC_SMC = {"L2": 5.0, "K": 25.0, "eta": 1.0, "phi_b": 0.05}
# docs/assumptions.md#scenario and Sec. 3.1
DOC_SCENARIO = {
    "duration": 50.0, "step": 2e-4, "log_interval": 0.01, "disturbance_amplitude": 0.5, "disturbance_interval": 0.01,
    "sine_frequency": 0.5, "load_time": 30.0, "load_factor": 2.0, "convergence_time": 10.0, "chattering_cutoff": 5.0,
    "divergence_rate": 1000.0,
}  # fmt: skip


@pytest.mark.parametrize(
    ("bundle", "expected"),
    [(ASSCGains, PAPER_ASSC), (ASCGains, PAPER_ASC), (CTCGains, DOC_CTC), (PDGGains, DOC_PDG), (SMCGains, DOC_SMC)],
    ids=["assc", "asc", "ctc", "pdg", "smc"],
)
def test_gain_defaults_are_their_sources(bundle, expected: dict) -> None:
    assert dataclasses.asdict(bundle()) == expected


def test_scenario_defaults_are_their_sources() -> None:
    sc = Scenario()
    assert {k: getattr(sc, k) for k in DOC_SCENARIO} == DOC_SCENARIO
    assert sc.phi0 == (0.01, 0.01, 0.01) and sc.disturbance == "uniform" and sc.elbow == "up" and sc.seed == 0


@pytest.mark.parametrize("name", BUILT_IN)
def test_parameter_bundles_are_immutable(name: str) -> None:
    """Frozen dataclasses: a run's gains cannot change under it."""
    c = make_controller(name)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.gains.K = 1.0 if hasattr(c.gains, "K") else c.gains.Kp  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.gains = None  # type: ignore[misc]


@pytest.mark.parametrize("name", ["ctc", "pdg", "smc"])
def test_fixed_laws_have_no_weights(name: str) -> None:
    from assc_verify.simulation.run import simulate

    c = make_controller(name)
    assert not c.adaptive and c.weight_count(3) == 0 and c.initial_weights(3).shape == (0,)
    run = simulate(c, Scenario(duration=0.1), robot=scorbot())
    assert run.result.W.shape == (run.result.t.size, 0) and run.metrics.final_weight_norm == 0.0


@pytest.mark.parametrize("name", ["assc", "asc"])
def test_adaptive_laws_start_from_zero_weights(name: str) -> None:
    c = make_controller(name)
    assert c.adaptive and c.weight_count(3) == 21 and not c.initial_weights(3).any()  # 7 centres x 3 joints
