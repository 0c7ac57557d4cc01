"""The robustness sweep: ranges, designs, the claim functions it calls, Dask against a serial loop.

Two computations that must agree, and their tolerance:
- the serial loop and the Dask cluster (with and without a worker killed mid-sweep) give the same
  verdict at every design point and margins equal to the last bit (the tasks are deterministic);
- a resumed sweep reads every task from its folder and gives the same verdicts as the first run.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from assc_verify.claims import CONFIRMED, REFUTED, ClaimSpec, Inputs, Judgement, Part, assumptions
from assc_verify.claims.registry import register_part, unregister_part
from assc_verify.errors import OptionError, ParameterError
from assc_verify.params import Plausible, printed_precision
from assc_verify.robustness import sweep
from assc_verify.robustness.design import make_design
from assc_verify.robustness.sensitivity import best_threshold, sensitivity

# ----------------------------------------------------------------------------- test doubles


@dataclass(frozen=True)
class DoubleEvidence:
    beta0: float


def double_evidence(inputs: Inputs, robot=None, *, seed: int = 0, delay: float = 0.0) -> DoubleEvidence:
    """The test part's evidence: ASC's beta0 (after a delay, for the tests that kill a worker mid-task)."""
    time.sleep(delay)
    return DoubleEvidence(inputs.gains("asc").beta0)


def _below_half(ev: DoubleEvidence, rules) -> Judgement:
    """Holds only for beta0 < 0.5 N m."""
    return Judgement(CONFIRMED if ev.beta0 < 0.5 else REFUTED, 0.5 - ev.beta0)


def _constant(ev: DoubleEvidence, rules) -> Judgement:
    return Judgement(CONFIRMED, 1.0)


DOUBLE = Part(
    "double",
    "a test double",
    (
        ClaimSpec("double.beta0_below_half", "a test double", "tests", ("asc.beta0", "assc.F"), _below_half),
        ClaimSpec("double.constant", "a test double", "tests", ("rules.load_ratio",), _constant),
    ),
    double_evidence,
)


@pytest.fixture
def double_group():
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # Dask workers need not import this file
    register_part(DOUBLE)
    yield DOUBLE
    unregister_part("double")
    cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


# ----------------------------------------------------------------------------- ranges


def test_every_assumed_value_has_a_range_around_its_default() -> None:
    table = assumptions(include_numerical=True)
    names = {a.name for a in table}
    assert {"asc.beta0", "assc.F", "scenario.convergence_time", "domain.e_max", "rules.chattering_ratio"} <= names
    for a in table:
        assert a.low <= a.default <= a.high and a.low < a.high, a
        assert a.scale in ("linear", "log") and (a.scale == "linear" or a.low > 0), a
        assert a.reason and a.unit
    swept = {a.name for a in assumptions()}
    assert "scenario.step" in names and "scenario.step" not in swept  # a numerical setting keeps its value


def test_a_range_that_excludes_the_default_is_refused() -> None:
    with pytest.raises(ParameterError, match="outside its plausible range"):
        Plausible(0.6, 1.0, "linear", "r").check("beta0", 0.5)
    with pytest.raises(ParameterError, match="low > 0"):
        Plausible(0.0, 1.0, "log", "r").check("x", 0.5)
    with pytest.raises(ParameterError, match="low < high"):
        Plausible(1.0, 1.0, "linear", "r").check("x", 1.0)
    with pytest.raises(OptionError, match="outside its plausible range") as info:  # named as the range option
        sweep("sim.chattering", samples=4, serial=True, ranges={"asc.beta0": (0.6, 1.0)}, progress=False)
    assert info.value.option == "range"


def test_bad_sweep_options_are_refused_by_name() -> None:
    with pytest.raises(OptionError, match="claims"):
        sweep("no.such.claim", samples=4, serial=True)
    with pytest.raises(OptionError, match="range"):
        sweep("model.M_spd", samples=4, serial=True, ranges={"no.such": (0, 1)})
    with pytest.raises(OptionError, match="scheduler"):
        sweep("model.M_spd", samples=4, scheduler="localhost")
    with pytest.raises(OptionError, match="assumption"):
        Inputs({"asc.beta00": 0.3})
    with pytest.raises(OptionError, match="finite"):
        Inputs({"asc.beta0": float("nan")})


def test_printing_precision_is_half_a_unit_of_the_last_digit() -> None:
    for printed, (lo, hi) in ((0.006, (0.0055, 0.0065)), (0.52, (0.515, 0.525)), (0.018, (0.0175, 0.0185))):
        got = printed_precision(printed)
        assert got == pytest.approx((lo, hi), rel=1e-12, abs=1e-15)
    kappas = {a.name: a for a in assumptions(printing_precision=True) if a.name.startswith("model.kappa")}
    assert len(kappas) == 13 and kappas["model.kappa1"].provenance == "paper"
    assert not any(a.name.startswith("model.kappa") for a in assumptions())  # off by default


def test_inputs_build_the_bundles_with_the_values_given() -> None:
    inp = Inputs({"asc.beta0": 0.3, "scenario.convergence_time": 12.0, "domain.e_max": 0.01, "model.kappa1": 0.0061})
    assert inp.gains("asc").beta0 == 0.3 and inp.controller("asc").gains.beta0 == 0.3
    assert inp.scenario(seed=4).convergence_time == 12.0 and inp.scenario(seed=4).seed == 4
    assert inp.domain().e_max == 0.01 and inp.paper().kappa1 == 0.0061
    assert Inputs().gains("asc").beta0 == 0.5  # every other value is the default


# ----------------------------------------------------------------------------- design and analysis


def test_the_design_is_seeded_space_filling_and_on_each_scale() -> None:
    table = {a.name: a for a in assumptions()}
    cols = [table["asc.beta0"], table["scenario.convergence_time"]]
    d1, d2, d3 = make_design(cols, 64, 1), make_design(cols, 64, 1), make_design(cols, 64, 2)
    assert np.array_equal(d1.unit, d2.unit) and not np.array_equal(d1.unit, d3.unit)
    v = d1.values
    assert v[:, 0].min() >= 0.1 and v[:, 0].max() <= 2.0 and v[:, 1].min() >= 5 and v[:, 1].max() <= 20
    # a log range puts as many points below the geometric mean as above it; a linear one at the midpoint
    assert abs(np.mean(v[:, 0] < np.sqrt(0.1 * 2.0)) - 0.5) < 0.1
    assert abs(np.mean(v[:, 1] < 12.5) - 0.5) < 0.1
    lhs = make_design(cols, 10, 0, "lhs")
    assert all(sorted(np.floor(lhs.unit[:, j] * 10).astype(int)) == list(range(10)) for j in range(2))


def test_sensitivity_names_the_assumption_that_drives_the_output() -> None:
    table = {a.name: a for a in assumptions()}
    cols = [table[n] for n in ("asc.beta0", "assc.F", "rules.load_ratio", "domain.e_max")]
    for n in (16, 64):  # Spearman below 32 points, RBD-FAST from there
        d = make_design(cols, n, 0)
        y = d.unit[:, 2] ** 2 + 0.01 * d.unit[:, 0]
        method, rows = sensitivity(d, y)
        assert method == ("spearman" if n < 32 else "rbd_fast")
        assert rows[0]["assumption"] == "rules.load_ratio" and rows[0]["index"] > 2 * rows[1]["index"]
        _, flat = sensitivity(d, np.ones(n))
        assert all(r["index"] == 0.0 for r in flat)
    # a dependence that is not monotone, which a rank correlation misses and RBD-FAST finds
    d = make_design(cols, 64, 0)
    _, rows = sensitivity(d, np.sin(2 * np.pi * d.unit[:, 1]))
    assert rows[0]["assumption"] == "assc.F" and rows[0]["index"] > 0.5


def test_a_driver_is_named_only_when_its_interval_clears_the_noise_floor() -> None:
    """A claim's output that depends on one column through a known formula names that column (its interval
    above the floor, the others' not); an output of pure noise over 20 unrelated columns names none at 64
    points, and says how many points would rank it or that nothing exceeds the floor."""
    from assc_verify.robustness.sensitivity import ClaimRobustness, points_to_rank

    table = assumptions()[:20]
    assert len(table) == 20
    d = make_design(table, 64, 0)
    _, rows = sensitivity(d, 3.0 * d.unit[:, 4] - 1.0)
    assert rows[0]["assumption"] == table[4].name and rows[0]["clears_floor"]
    assert rows[0]["interval"][0] <= rows[0]["index"] <= rows[0]["interval"][1]
    assert not any(r["clears_floor"] for r in rows[1:])
    assert all(r["floor"] == rows[0]["floor"] > 0 for r in rows)
    noise = np.random.default_rng(7).normal(size=64)
    _, rows = sensitivity(d, noise)
    assert not any(r["clears_floor"] for r in rows), [r for r in rows if r["clears_floor"]]
    verdicts = np.where(noise > 0, CONFIRMED, REFUTED)
    c = ClaimRobustness("toy.noise", "toy", REFUTED, {CONFIRMED: 0.5, REFUTED: 0.5}, False, rows, "verdict",
                        None, None, 64)  # fmt: skip
    assert c.drivers == [] and "too few to rank what it reads" in c.summary() and "flips with" not in c.summary()
    need = points_to_rank(rows, 64)
    assert need is None or (need > 64 and need & (need - 1) == 0)
    assert len(verdicts) == 64


def test_a_column_the_design_ties_to_the_driver_is_not_named_beside_it() -> None:
    """The sweep's own design (its 31 columns, 64 Sobol points, seed 0) ties hardware.supply_voltage to
    hardware.rotor_inertia: an output linear in the rotor inertia's column alone gives the supply voltage an index
    that clears the permutation floor (the check objects to what the floor alone would name).  The forward
    selection names the rotor inertia alone, and on an output that both drive names both."""
    from assc_verify.claims import parts
    from assc_verify.claims.assumptions import assumption_table
    from assc_verify.robustness.sensitivity import forward_drivers
    from assc_verify.robustness.sweep import _subdesign

    table = assumption_table()
    read = {n for p in parts().values() for n in p.swept_inputs}
    d = make_design([a for n, a in table.items() if n in read and a.swept], 64, 0)
    sub = _subdesign(d, {n for n in read if n.startswith("hardware.")})
    names = [a.name for a in sub.assumptions]
    j, k = names.index("hardware.rotor_inertia"), names.index("hardware.inductance")
    y = sub.unit[:, j]
    _, rows = sensitivity(sub, y)
    assert {r["assumption"] for r in rows if r["clears_floor"]} == {"hardware.rotor_inertia", "hardware.supply_voltage"}
    assert forward_drivers(sub, y, rows) == ["hardware.rotor_inertia"]
    both = sub.unit[:, j] + 0.6 * np.sin(np.pi * sub.unit[:, k])
    _, rows = sensitivity(sub, both)
    assert forward_drivers(sub, both, rows) == ["hardware.rotor_inertia", "hardware.inductance"]


def test_the_boundary_is_the_threshold_that_separates_the_verdicts() -> None:
    table = {a.name: a for a in assumptions()}
    d = make_design([table["assc.F"], table["asc.beta0"]], 40, 3)
    rule = best_threshold(d, d.values[:, 1] < 0.7)
    assert rule["assumption"] == "asc.beta0" and rule["side"] == "<" and rule["matches"] == 40
    below, above = d.values[d.values[:, 1] < 0.7, 1].max(), d.values[d.values[:, 1] >= 0.7, 1].min()
    assert below < rule["threshold"] < above


# ----------------------------------------------------------------------------- the sweep


def test_a_claim_that_depends_on_an_assumption_is_fragile_and_one_that_does_not_is_robust(double_group) -> None:
    res = sweep("double.*", samples=32, seed=5, serial=True, progress=False)
    dep, const = res.claim("double.beta0_below_half"), res.claim("double.constant")
    assert not dep.robust and dep.default_verdict == REFUTED  # beta0 = 0.5 is not below 0.5
    assert dep.sensitivity[0]["assumption"] == "asc.beta0"
    assert dep.boundary_rule["assumption"] == "asc.beta0" and dep.boundary_rule["side"] == "<"
    assert dep.boundary_rule["matches"] == 32 and "confirmed when asc.beta0 <" in dep.boundary
    assert 0 < dep.shares[CONFIRMED] < 1 and sum(dep.shares.values()) == pytest.approx(1.0)
    beta = np.array([p["asc.beta0"] for p in (res.design.point(i) for i in range(32))])
    assert dep.shares[CONFIRMED] == pytest.approx(np.mean(beta < 0.5))
    assert const.robust and const.shares == {CONFIRMED: 1.0} and const.boundary is None
    assert "robust (confirmed at all 32 points)" == const.summary()


def test_a_resumed_sweep_recomputes_nothing(double_group, tmp_path: Path) -> None:
    first = sweep("double.*", samples=8, seed=1, serial=True, out=tmp_path, progress=False)
    assert first.points_computed == 9 and first.points_from_cache == 0  # 8 points and the defaults
    again = sweep("double.*", samples=8, seed=1, serial=True, out=tmp_path, progress=False)
    assert again.points_computed == 0 and again.points_from_cache == 9
    assert again.verdict_table() == first.verdict_table()
    stored = sorted((tmp_path / "points").glob("*.json"))
    stored[0].unlink()  # an interrupted sweep: one task missing
    stored[1].write_text("{torn")  # and one torn file
    from assc_verify.robustness.tasks import StoredResultWarning

    with pytest.warns(StoredResultWarning, match="1 stored result"):  # the torn one; the missing one is no lie
        third = sweep("double.*", samples=8, seed=1, serial=True, out=tmp_path, progress=False)
    assert third.points_computed == 2 and third.verdict_table() == first.verdict_table()
    other = sweep("double.*", samples=8, seed=2, serial=True, out=tmp_path, progress=False)
    assert other.points_computed == 9  # another design is another set of tasks


def _margins(res) -> dict[str, list]:
    return {c.id: [r["claims"][c.id]["margin"] for r in res.results[c.group]] for c in res.claims}


def test_serial_and_dask_results_are_identical() -> None:
    kw = dict(samples=6, seed=3, settings={"model": {"samples": 200}}, progress=False, figures=False)
    serial = sweep("model.*", serial=True, **kw)
    dask = sweep("model.*", workers=2, **kw)
    assert dask.scheduler == "local" and dask.workers == 2 and dask.points_computed == 7
    assert dask.verdict_table() == serial.verdict_table()
    assert _margins(dask) == _margins(serial)
    assert [c.to_dict()["summary"] for c in dask.claims] == [c.to_dict()["summary"] for c in serial.claims]


def test_a_killed_worker_still_yields_the_complete_identical_result_set(double_group) -> None:
    killed = []

    def kill_one(client) -> None:
        time.sleep(0.6)  # let the workers start on their tasks
        pids = client.run(os.getpid)
        addr, pid = sorted(pids.items())[0]
        os.kill(pid, signal.SIGKILL)
        killed.append(addr)

    kw = dict(samples=16, seed=4, settings={"double": {"delay": 0.25}}, progress=False)
    serial = sweep("double.*", serial=True, **kw)
    dask = sweep("double.*", workers=2, on_start=kill_one, **kw)
    assert killed  # a worker was killed during the sweep
    assert dask.points_computed == 17
    assert dask.verdict_table() == serial.verdict_table() and _margins(dask) == _margins(serial)


def test_the_simulation_claims_as_functions_of_the_assumptions() -> None:
    """The simulation claims re-judged at two points of the sweep's ranges, against their rules:
    a smaller chattering threshold can only keep or turn a chattering verdict to refuted, and a lower
    ASC switching gain changes ASC's runs (its margin moves), not ASSC's."""
    from assc_verify.claims import simulation

    base = simulation.evidence(Inputs(), seeds=(0,))
    claims = simulation.PART.judge_all(base, Inputs().rules())
    assert tuple(claims) == simulation.PART.claim_ids and all(c.margin is not None for c in claims.values())
    strict = Inputs({"rules.chattering_ratio": 0.3}).rules()
    chat = simulation.PART.judge_all(base, strict)["sim.chattering"]
    assert chat.margin == pytest.approx(claims["sim.chattering"].margin - 0.2)
    low = simulation.evidence(Inputs({"asc.beta0": 0.2}), seeds=(0,))
    assert dataclasses.replace(low.assc, wall_s=0.0) == dataclasses.replace(base.assc, wall_s=0.0)
    assert low.asc.tv != base.asc.tv


# ----------------------------------------------------------------------------- command line


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "assc_verify.cli", *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=600
    )


def test_robustness_cli_json_and_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    r = _cli("robustness", "--claims", "model.M_spd,model.property1_C", "--samples", "4", "--serial", "--quiet",
             "--out", str(out), "--json", cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"design", "scheduler", "workers", "wall_time_s", "points_computed", "points_from_cache", "claims"} <= set(d)
    assert d["design"]["method"] == "sobol" and d["design"]["samples"] == 4
    assert {"name", "low", "high", "scale", "default"} <= set(d["design"]["assumptions"][0])
    assert [c["id"] for c in d["claims"]] == ["model.M_spd", "model.property1_C"]
    for c in d["claims"]:
        assert {"id", "default_verdict", "shares", "robust", "sensitivity", "boundary"} <= set(c)
    assert (out / "robustness.json").is_file()
    for bad in (["--claims", "nothing.*"], ["--range", "asc.beta0=0.6:1"], ["--range", "asc.beta0"],
                ["--samples", "0"], ["--scheduler", "nowhere"]):  # fmt: skip
        r = _cli("robustness", "--serial", "--samples", "4", "--out", str(out), *bad, cwd=tmp_path)
        assert r.returncode == 2, (bad, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = _cli("robustness", "--list", cwd=tmp_path)
    assert r.returncode == 0 and "asc.beta0" in r.stdout and "not swept" in r.stdout


def test_a_running_cluster_is_used_through_its_scheduler_address(double_group) -> None:
    import logging

    from dask.distributed import LocalCluster

    kw = dict(samples=6, seed=6, progress=False)
    serial = sweep("double.*", serial=True, **kw)
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR) as c:
        remote = sweep("double.*", scheduler=c.scheduler_address, **kw)
    assert remote.scheduler == c.scheduler_address and remote.workers == 1
    assert remote.verdict_table() == serial.verdict_table() and _margins(remote) == _margins(serial)


# ----------------------------------------------------------------------------- stored results and inputs that lie

LIES = {
    "empty object": "{}",
    "a list": "[]",
    "claims emptied": None,  # built from the real record below
    "unknown verdict": None,
    "string wall_s": None,
    "verdict edited": None,
    "another task's record": None,
    "not UTF-8": b"\xff\xfe\x00garbage",
}


def _lie(record: dict, other: dict, case: str) -> str | bytes:
    r = json.loads(json.dumps(record))
    res = r["result"]
    if case == "claims emptied":
        res["claims"] = {}
    elif case == "unknown verdict":
        next(iter(res["claims"].values()))["verdict"] = "probably"
    elif case == "string wall_s":
        res["wall_s"] = "fast"
    elif case == "verdict edited":  # a valid shape, but not what was computed: the checksum says so
        c = next(iter(res["claims"].values()))
        c["verdict"] = REFUTED if c["verdict"] == CONFIRMED else CONFIRMED
    elif case == "another task's record":
        return json.dumps(other)
    else:
        return LIES[case]  # type: ignore[return-value]
    return json.dumps(r)


@pytest.mark.parametrize("case", list(LIES))
def test_a_stored_result_that_lies_is_computed_again_with_a_warning(double_group, tmp_path: Path, case: str) -> None:
    """Two computations: a fresh sweep and a sweep over a folder whose stored result was replaced; the
    verdicts must be equal, the replaced file refused (a warning naming it) and computed again."""
    from assc_verify.robustness.tasks import StoredResultWarning

    first = sweep("double.*", samples=4, seed=1, serial=True, out=tmp_path, progress=False, figures=False)
    files = sorted((tmp_path / "points").glob("*.json"))
    records = [json.loads(f.read_text()) for f in files]
    text = _lie(records[0], records[1], case)
    (files[0].write_bytes if isinstance(text, bytes) else files[0].write_text)(text)
    with pytest.warns(StoredResultWarning, match="failed their check"):
        again = sweep("double.*", samples=4, seed=1, serial=True, out=tmp_path, progress=False, figures=False)
    assert again.points_computed == 1 and again.points_from_cache == 4
    assert list(again.points_rejected) == [files[0].name]
    assert again.verdict_table() == first.verdict_table()
    assert again.to_dict()["points_rejected"] == again.points_rejected


def test_the_cli_says_in_one_line_that_stored_results_were_recomputed(double_group, tmp_path: Path, capsys) -> None:
    from assc_verify.cli import main

    argv = ["robustness", "--claims", "double.*", "--samples", "4", "--serial", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    capsys.readouterr()
    next((tmp_path / "points").glob("*.json")).write_text("{}")
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["points_computed"] == 1
    warning = [ln for ln in err.splitlines() if "warning:" in ln]
    assert len(warning) == 1 and "1 stored result(s)" in warning[0] and "Traceback" not in err


@pytest.mark.parametrize(
    "content",
    [
        '{"claims": [1, "x", null], "design": {}}',
        '{"claims": [], "design": {"method": "sobol", "samples": -1, "seed": 0, "assumptions": []}}',
        b"\xff\xfe not UTF-8",
        "[]",
        '{"design": {"method": "sobol", "samples": 4, "seed": 0, "assumptions": []}, "claims": [{"id":'
        ' "model.M_spd", "group": "model", "default_verdict": "confirmed", "robust": true, "summary": "",'
        ' "shares": {"confirmed": 1.0}, "figure": "../../etc/passwd"}]}',
    ],
    ids=["claims of the wrong type", "negative samples", "not UTF-8", "a list", "a figure outside the folder"],
)
def test_report_refuses_a_bad_robustness_json_before_any_job(tmp_path: Path, capsys, content) -> None:
    from assc_verify.cli import main

    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    target = sweep_dir / "robustness.json"
    (target.write_bytes if isinstance(content, bytes) else target.write_text)(content)
    t0 = time.perf_counter()
    code = main(["report", "--robustness", str(sweep_dir), "--out", str(tmp_path / "rep"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "--robustness" in err and len(err.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 10.0 and not (tmp_path / "rep").exists()


@pytest.mark.parametrize(
    ("rng", "said"),
    [
        ({"model.g": (-10.0, 10.0)}, "model.g = -10 is not a value it may take"),
        ({"model.g": (-1e308, 1e308)}, "overflow a double"),
        ({"asc.beta0": (0.0, 1.0, "log")}, "log-scale range needs low > 0"),
        ({"asc.beta0": ("a", 1.0)}, "asc.beta0"),
    ],
    ids=["negative gravity", "huge", "log from zero", "text"],
)
def test_a_range_outside_the_values_validity_is_refused_before_the_sweep(rng: dict, said: str) -> None:
    with pytest.raises(OptionError, match=said) as info:
        sweep("sim.*", samples=2, serial=True, progress=False, ranges=rng)
    assert info.value.option == "range"


def test_the_range_option_is_named_on_the_command_line(capsys) -> None:
    from assc_verify.cli import main

    assert main(["robustness", "--claims", "sim.*", "--samples", "2", "--serial", "--range", "model.g=-1:10"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("assc-verify robustness: error: --range=") and "model.g = -1" in err


def test_printing_precision_points_past_feasibility_are_judged_not_checkable(tmp_path: Path) -> None:
    """kappa4 = kappa7 sits on the boundary of the realisable kappas: points where the printing precision
    moves kappa4 above kappa7 have no rigid body; the sweep judges them (not checkable) and counts them."""
    res = sweep("model.*", samples=8, serial=True, progress=False, figures=False, printing_precision=True)
    rows = res.results["model"]
    infeasible = [r for r in rows if "infeasible" in r]
    assert infeasible and all("second moment" in r["infeasible"] or "mass" in r["infeasible"] for r in infeasible)
    assert all(c["verdict"] == "not checkable" for r in infeasible for c in r["claims"].values())
    assert len(infeasible) < len(rows) or all("kappa" in r["infeasible"] for r in infeasible)


def test_robustness_list_json_is_json(capsys) -> None:
    from assc_verify.cli import main

    assert main(["robustness", "--list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"name", "low", "high", "default", "unit", "swept"} <= set(rows[0])
    assert any(r["name"] == "asc.beta0" for r in rows)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"ranges": [("asc.beta0", 0.1, 1.0)]}, "ranges"),
        ({"settings": {"model": {"bogus": 1}}}, "settings"),
        ({"settings": {"model": 3}}, "settings"),
    ],
    ids=["ranges as a list", "unknown setting", "settings not a mapping"],
)
def test_sweep_arguments_of_the_wrong_kind_are_typed_errors(kwargs: dict, error: str) -> None:
    from assc_verify.errors import AsscError

    with pytest.raises(AsscError, match=error):
        sweep("model.*", samples=2, serial=True, progress=False, **kwargs)


# ----------------------------------------------------------------------------- flip points
@dataclass(frozen=True)
class GainsEvidence:
    beta0: float
    F_assc: float
    F_asc: float


def gains_evidence(inputs: Inputs, robot=None, *, seed: int = 0) -> GainsEvidence:
    return GainsEvidence(inputs.gains("asc").beta0, inputs.gains("assc").F, inputs.gains("asc").F)


def _beta0_formula(ev: GainsEvidence, rules) -> Judgement:
    """Confirmed while beta0^2 < 0.3 N^2 m^2: it flips at sqrt(0.3) = 0.5477 N m going up."""
    return Judgement(CONFIRMED if ev.beta0**2 < 0.3 else REFUTED, 0.3 - ev.beta0**2)


def _ratio(ev: GainsEvidence, rules) -> Judgement:
    """Confirmed while ASSC's F is below 1.5 times ASC's: a rule on the ratio only."""
    return Judgement(CONFIRMED if ev.F_assc < 1.5 * ev.F_asc else REFUTED, 1.5 - ev.F_assc / ev.F_asc)


def test_a_flip_point_is_found_where_the_formula_puts_it_and_a_ratio_by_its_ratio() -> None:
    """Two computations: the bisection's flip point and the formula's (sqrt(0.3) N m), to 1e-6 relative; a claim on
    a ratio of two gains flips at that ratio, and neither gain alone flips it inside its range unless the ratio
    crosses 1.5 there (the flip of each alone is where the ratio reaches 1.5)."""
    from assc_verify.robustness.flips import flip_points

    part = Part(
        "gains",
        "toy",
        (
            ClaimSpec("gains.beta0", "q", "w", ("asc.beta0",), _beta0_formula),
            ClaimSpec("gains.ratio", "q", "w", ("assc.F", "asc.F"), _ratio),
        ),
        gains_evidence,
    )
    found, n = flip_points(part, "gains.beta0", rtol=1e-9)
    up = [f for f in found if f.assumption == "asc.beta0" and f.direction == "up"]
    assert len(up) == 1 and up[0].value == pytest.approx(math.sqrt(0.3), rel=1e-6) and up[0].verdict == REFUTED
    assert up[0].unit == "N m" and up[0].text().startswith("asc.beta0 = 0.548 N m (")
    assert up[0].inside_range == (assumptions_by_name()["asc.beta0"].high >= math.sqrt(0.3)) and n < 80
    found, _ = flip_points(part, "gains.ratio", rtol=1e-9)
    assert flip_points(part, "gains.ratio", rtol=1e-9, workers=2)[0] == found  # on two processes, the same
    assert flip_points(part, "gains.ratio", rtol=1e-9, workers=2, dask=True)[0] == found  # and on Dask
    ratio = [f for f in found if f.assumption == "assc.F / asc.F"]
    assert [f.direction for f in ratio] == ["up"] and ratio[0].value == pytest.approx(1.5, rel=1e-6)
    t = {a.name: a for a in assumptions()}
    for f in found:
        if f.assumption == "assc.F":  # alone: where assc.F / default asc.F reaches 1.5
            assert f.value == pytest.approx(1.5 * t["asc.F"].default, rel=1e-6)
        if f.assumption == "asc.F":
            assert f.value == pytest.approx(t["assc.F"].default / 1.5, rel=1e-6)


def assumptions_by_name() -> dict:
    return {a.name: a for a in assumptions()}


@dataclass(frozen=True)
class StatedEvidence:
    period: float
    K2: float
    beta0: float


def stated_evidence(inputs: Inputs, robot=None, *, seed: int = 0) -> StatedEvidence:
    return StatedEvidence(inputs.loop().period, inputs.gains("assc").K2, inputs.gains("asc").beta0)


def _period_rule(ev: StatedEvidence, rules) -> Judgement:
    """Confirmed below a period of 4 ms: the paper's 10 ms refutes it."""
    return Judgement(CONFIRMED if ev.period < 4e-3 else REFUTED, math.log(4e-3 / ev.period))


def _switching_ratio(ev: StatedEvidence, rules) -> Judgement:
    """Confirmed while ASSC's K2 is below 1.5 times ASC's beta0 (a rule on the switching gains' ratio)."""
    return Judgement(CONFIRMED if ev.K2 < 1.5 * ev.beta0 else REFUTED, 1.5 - ev.K2 / ev.beta0)


def test_a_stated_value_is_searched_for_what_it_would_take_and_named_as_the_papers(monkeypatch) -> None:
    """Two computations: the bisection's flip of the stated period and the rule's 4 ms, to 1e-6 relative.  A stated
    value is searched only for the claims of flips.ALWAYS, and its flip is never inside a plausible range; the
    switching gains' ratio (ASSC's stated K2 over ASC's assumed beta0) is searched for any claim reading both."""
    from assc_verify.robustness import flips

    part = Part(
        "stated",
        "toy",
        (
            ClaimSpec("stated.period", "q", "w", ("loop.period",), _period_rule),
            ClaimSpec("stated.switching", "q", "w", ("assc.K2", "asc.beta0"), _switching_ratio),
        ),
        stated_evidence,
    )
    assert flips.flip_points(part, "stated.period", rtol=1e-9)[0] == []  # not one of ALWAYS: not searched
    named, _ = flips.flip_points(part, "stated.period", rtol=1e-9, names=["loop.period"])  # unless named
    assert [f.assumption for f in named] == ["loop.period"]
    with pytest.raises(OptionError, match="asc.F"):
        flips.flip_points(part, "stated.period", names=["asc.F"])
    monkeypatch.setattr(flips, "ALWAYS", ("stated.period",))
    found, _ = flips.flip_points(part, "stated.period", rtol=1e-9)
    assert [(f.assumption, f.direction, f.provenance) for f in found] == [("loop.period", "down", "paper")]
    assert found[0].value == pytest.approx(4e-3, rel=1e-6) and found[0].verdict == CONFIRMED
    assert not found[0].inside_range and "the paper's value is 0.01 s; confirmed past it" in found[0].text()
    ratio = [f for f in flips.flip_points(part, "stated.switching", rtol=1e-9)[0] if "/" in f.assumption]
    assert [(f.assumption, f.direction, f.provenance) for f in ratio] == [("assc.K2 / asc.beta0", "up", "paper")]
    assert (
        ratio[0].value == pytest.approx(1.5, rel=1e-6) and "1 at the defaults, one of them a value" in ratio[0].text()
    )


def test_a_stated_value_outside_its_what_if_range_is_refused_by_name() -> None:
    with pytest.raises(OptionError, match="period"):
        Inputs({"loop.period": -1.0}).loop()
    with pytest.raises(OptionError, match="loop.perid"):
        Inputs({"loop.perid": 0.01})


def test_the_flip_search_covers_the_fragile_claims_and_the_always_searched_ones(double_group, monkeypatch) -> None:
    """With --flips, a fragile claim gets its flip points (here "beta0 < 0.5 N m", refuted at the default 0.5 N m,
    flips just below it) and a robust one only if it is one of flips.ALWAYS; a claim that never flips says so."""
    from assc_verify.robustness import flips

    monkeypatch.setattr(flips, "ALWAYS", ("double.constant",))
    res = sweep("double.*", samples=8, seed=1, serial=True, progress=False, figures=False, flips=True)
    dep, const = res.claim("double.beta0_below_half"), res.claim("double.constant")
    assert const.robust and const.flip_points == [] and "no single assumption it reads flips it" in const.summary()
    assert not dep.robust and dep.flip_points and all(f["assumption"] == "asc.beta0" for f in dep.flip_points)
    assert [f["direction"] for f in dep.flip_points] == ["down"]  # below 0.5 N m it holds
    assert dep.flip_points[0]["value"] == pytest.approx(0.5, rel=2e-2) and dep.flip_points[0]["inside_range"]
    plain = sweep("double.*", samples=8, seed=1, serial=True, progress=False, figures=False)
    assert all(c.flip_points is None for c in plain.claims)


def _honest_sweep() -> dict:
    return {
        "design": {"method": "sobol", "samples": 4, "seed": 0, "assumptions": []},
        "claims": [
            {"id": "model.M_spd", "group": "model", "default_verdict": "confirmed", "robust": True, "summary": "s",
             "shares": {"confirmed": 1.0}, "points": 4, "figure": None, "flip_points": None},
            {"id": "model.property2", "group": "model", "default_verdict": "confirmed", "robust": False,
             "summary": "s", "shares": {"confirmed": 0.5, "refuted": 0.5}, "points": 4, "figure": None,
             "flip_points": [{"assumption": "model.g", "value": 9.0, "inside_range": True, "direction": "down",
                              "verdict": "refuted", "default": 9.81, "unit": "m/s^2", "provenance": "assumed"}]},
        ],
    }  # fmt: skip


def _sweep_lie(edit):
    d = _honest_sweep()
    edit(d)
    return d


SWEEP_LIES = {  # the lie, and a word of the reason it is refused for
    "an unknown claim id": (lambda d: d["claims"][0].update(id="model.nothing"), "not a claim"),
    "shares summing to 2": (lambda d: d["claims"][1]["shares"].update(confirmed=1.0, refuted=1.0), "add up to 2"),
    "robust with half the points refuted": (lambda d: d["claims"][1].update(robust=True), "said robust"),
    "a flip point at NaN": (lambda d: d["claims"][1]["flip_points"][0].update(value=float("nan")), "finite"),
    "a flip point without its keys": (lambda d: d["claims"][1]["flip_points"][0].pop("value"), "has no value"),
    "a claim listed twice": (lambda d: d["claims"].append(dict(d["claims"][0])), "twice"),
    "method banana with 0 samples": (lambda d: d["design"].update(method="banana", samples=0), "method"),
    "flip points as a string": (lambda d: d["claims"][1].update(flip_points="model.g = 9"), "not a list"),
}


@pytest.mark.parametrize("lie", list(SWEEP_LIES))
def test_a_robustness_json_that_lies_is_refused_naming_what(lie: str) -> None:
    """The honest file passes the check; each lie in it (of the eight a hostile sweep found accepted) is refused
    with the reason, so that findings.md never prints 'nan' or fails on a missing key."""
    from assc_verify.robustness.tasks import check_sweep_json

    edit, word = SWEEP_LIES[lie]
    assert check_sweep_json(_honest_sweep()) is None
    why = check_sweep_json(_sweep_lie(edit))
    assert why is not None and word in why, (lie, why)


def test_a_fragile_claims_verdict_map_says_each_points_values_and_verdict_on_hover(double_group, tmp_path) -> None:
    """The verdict map's SVG against the sweep itself (two records of one sweep): each design point's marker has
    a hover text with its design values (to 4 digits) and the verdict the sweep stored for it, one text per
    point; the report's web page shows the map inline in the claim's row, its ids prefixed, and names the map
    beside the claim."""
    import html as html_mod
    import json
    import re
    import xml.etree.ElementTree as ET

    from assc_verify.report.html import write_html

    res = sweep("double.*", samples=12, seed=2, serial=True, out=tmp_path, progress=False)
    c = res.claim("double.beta0_below_half")
    assert c.figure == "robustness_double_beta0_below_half.png" and (tmp_path / c.figure).is_file()
    svg = ET.parse(tmp_path / "robustness_double_beta0_below_half.svg").getroot()
    ns = "{http://www.w3.org/2000/svg}"
    tips = {g.get("id"): g.find(f"{ns}title").text for g in svg.iter(f"{ns}g") if g.find(f"{ns}title") is not None}
    verdicts = res.verdict_table()["double.beta0_below_half"]
    assert len(tips) == len(verdicts) == 12
    for k, v in enumerate(verdicts):
        point = res.design.point(k)
        text = tips[f"point-{k}"]
        assert text.endswith(f": {v}") and f"asc.beta0 = {point['asc.beta0']:.4g}" in text, text
    results = {
        "paper": {"title": "T", "authors": "A", "venue": "V"},
        "robot": {"name": "r", "joints": 3, "dynamics": "d", "digest": "x"},
        "generator": {"version": "0", "generated_utc": "now", "python": "3", "platform": "p"},
        "options": {"seed": 0}, "summary": {"confirmed": 0, "refuted": 1, "not checkable": 0},
        "claims": [{"id": c.id, "quote": "q", "where": "w", "verdict": "refuted", "evidence": "e", "figure": None,
                    "margin": -0.1}],
        "sections": {}, "assumed": [], "parameters": [], "wall_time_s": 1.0,
        "robustness": json.loads((tmp_path / "robustness.json").read_text()),
    }  # fmt: skip
    page = write_html(tmp_path, results, "cmd").read_text(encoding="utf-8")
    fid = "fig-robustness_double_beta0_below_half_png"
    assert f'class="fig-slot" data-fig="{fid}"' in page and f'<figure id="{fid}"' in page
    assert f'id="{fid}-point-0"' in page and 'id="point-0"' not in page  # prefixed, so no id is shared
    assert html_mod.escape(tips["point-0"], quote=False) in page
    assert not re.search(r'(url\(#|href="#)(?!fig-)', page)  # every reference inside the SVG follows its ids
