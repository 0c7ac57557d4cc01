"""The report's jobs' stored results (assc_verify.claims.stored): keyed by inputs and code, verified on reading,
refused when a law they ran has changed, and a whole report reused from them."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from assc_verify.claims import stored
from assc_verify.claims.parallel import Job
from assc_verify.control import make_controller
from assc_verify.report import ReportOptions


@dataclasses.dataclass(frozen=True)
class Toy:
    """A job's value as a section is: figures it names, results that name a file in the report's folder."""

    figures: list[str]
    results: dict


def _toy_run(law: str, calls: list[str]):  # type: ignore[no-untyped-def]
    """A job runner that builds the law ``law``, writes a figure and a file of its own folder, and counts calls."""

    def run(job, out_dir, *args):  # type: ignore[no-untyped-def]
        calls.append(job.key)
        make_controller(law)
        (out_dir / f"{job.key}.png").write_bytes(b"png of " + job.key.encode())
        (out_dir / job.key).mkdir(exist_ok=True)
        (out_dir / job.key / "made.c").write_text("int x;\n")
        return Toy([f"{job.key}.png"], {"file": str(out_dir / job.key / "made.c"), "n": 3})

    return run


def _call(runner, job, out_dir: Path, lines: list[str]):  # type: ignore[no-untyped-def]
    out_dir.mkdir(parents=True, exist_ok=True)
    return runner(job, out_dir, None, None, 1, None, {}, lines.append)


def test_a_stored_result_is_reused_with_its_files_and_its_paths_in_the_new_folder(tmp_path: Path) -> None:
    """Computed once, then read back into another folder (two runs of one job): the value equal but for the path
    of its own file, which now names the new folder; the figure and the folder's file restored byte for byte; the
    second run does not call the job and says it reused the stored result."""
    calls: list[str] = []
    job = Job("toy", "toy", 1.0)
    runner = stored.StoredJobs(_toy_run("assc", calls), tmp_path / "store", {"toy": "k1"})
    lines: list[str] = []
    first = _call(runner, job, tmp_path / "a", lines)
    second = _call(runner, job, tmp_path / "b", lines)
    assert calls == ["toy"]
    assert second.results == {"file": str(tmp_path / "b" / "toy" / "made.c"), "n": 3}
    assert first.figures == second.figures
    assert (tmp_path / "b" / "toy.png").read_bytes() == b"png of toy"
    assert (tmp_path / "b" / "toy" / "made.c").read_text() == "int x;\n"
    assert any("reused the stored result k1" in line for line in lines)
    manifest = json.loads((tmp_path / "store" / "k1" / "manifest.json").read_text())
    assert manifest["laws"] == {"ASSC": stored.law_digests()["ASSC"]}  # the law the job built, and only it


@pytest.mark.parametrize("damage", ["value.pickle", "files/toy.png", "manifest.json"])
def test_a_stored_result_that_does_not_match_its_checksum_is_computed_again(tmp_path: Path, damage: str) -> None:
    """An entry with one file changed after it was stored: refused with a line that says why, computed again."""
    calls: list[str] = []
    job = Job("toy", "toy", 1.0)
    runner = stored.StoredJobs(_toy_run("assc", calls), tmp_path / "store", {"toy": "k1"})
    _call(runner, job, tmp_path / "a", [])
    path = tmp_path / "store" / "k1" / damage
    path.write_bytes(path.read_bytes()[:-3] + b"xyz")
    lines: list[str] = []
    value = _call(runner, job, tmp_path / "b", lines)
    assert calls == ["toy", "toy"] and value.results["n"] == 3
    assert any("could not be used" in line and "computed again" in line for line in lines), lines


def test_a_change_to_one_law_computes_again_only_the_jobs_that_built_it(tmp_path: Path, monkeypatch) -> None:
    """Two jobs, one building ASSC and one ASC, stored; then ASC's digest changes (as an edit of its class would
    change it): the ASC job is computed again, saying which law changed, and the ASSC job is reused.  A job that
    read the ASC job's value (its ``needs``) records ASC among its laws too."""
    calls: list[str] = []
    store = tmp_path / "store"
    a = stored.StoredJobs(_toy_run("assc", calls), store, {"uses_assc": "ka"})
    b = stored.StoredJobs(_toy_run("asc", calls), store, {"uses_asc": "kb", "reads_asc": "kc"})
    _call(a, Job("uses_assc", "", 1.0), tmp_path / "1", [])
    _call(b, Job("uses_asc", "", 1.0), tmp_path / "1", [])
    c = stored.StoredJobs(_toy_run("ctc", calls), store, {"uses_asc": "kb", "reads_asc": "kc"})
    _call(c, Job("reads_asc", "", 1.0, needs=("uses_asc",)), tmp_path / "1", [])
    assert set(json.loads((store / "kc" / "manifest.json").read_text())["laws"]) == {"CTC", "ASC"}
    real = stored.law_digests()
    monkeypatch.setattr(stored, "law_digests", lambda: {**real, "ASC": "0" * 64})
    calls.clear()
    lines: list[str] = []
    _call(a, Job("uses_assc", "", 1.0), tmp_path / "2", lines)
    _call(b, Job("uses_asc", "", 1.0), tmp_path / "2", lines)
    _call(c, Job("reads_asc", "", 1.0, needs=("uses_asc",)), tmp_path / "2", lines)
    assert calls == ["uses_asc", "reads_asc"]
    assert sum("computed with another ASC" in line for line in lines) == 2


def test_fresh_computes_every_job_again_and_stores_it(tmp_path: Path) -> None:
    calls: list[str] = []
    job = Job("toy", "toy", 1.0)
    _call(stored.StoredJobs(_toy_run("assc", calls), tmp_path / "s", {"toy": "k"}), job, tmp_path / "a", [])
    _call(stored.StoredJobs(_toy_run("assc", calls), tmp_path / "s", {"toy": "k"}, fresh=True), job, tmp_path / "b", [])
    assert calls == ["toy", "toy"] and (tmp_path / "s" / "k" / "manifest.json").is_file()


def test_the_key_follows_the_inputs_that_change_numbers_and_not_the_others(tmp_path: Path) -> None:
    """job_key against the options: a seed, a sample count, a needed job's key or a URDF's content moves it; the
    worker count, the sections skipped, the robustness folder, the store and --fresh do not."""
    from assc_verify.plugins import default_robot

    robot = default_robot()
    base = ReportOptions()
    key = stored.job_key("model", base, robot, {})
    for same in (dict(workers=1), dict(skip=("embedded",)), dict(store=tmp_path), dict(fresh=True)):
        assert stored.job_key("model", dataclasses.replace(base, **same), robot, {}) == key, same
    for other in (dict(seed=1), dict(samples=10)):
        assert stored.job_key("model", dataclasses.replace(base, **other), robot, {}) != key, other
    assert stored.job_key("stability", base, robot, {"sampled.asc": "x"}) != stored.job_key(
        "stability", base, robot, {"sampled.asc": "y"}
    )
    assert stored.job_key("simulation", base, robot, {}) != key
    urdf = tmp_path / "a.urdf"
    urdf.write_text("<robot name='a'/>")
    with_urdf = stored.job_key("model", dataclasses.replace(base, urdf=urdf), robot, {})
    urdf.write_text("<robot name='b'/>")
    assert stored.job_key("model", dataclasses.replace(base, urdf=urdf), robot, {}) != with_urdf


def test_the_code_digest_holds_laws_py_without_its_laws() -> None:
    """What every job shares of control/laws.py keeps its helpers and drops each law class (ASSC, ..., SMC) and
    its gains class, which each stored result checks on its own."""
    common = stored._laws_common()
    assert "def rbf(" in common and "class Controller" in common
    for name in ("ASSC", "ASC", "CTC", "PDG", "SMC"):
        assert f"class {name}(Controller)" not in common and f"<law class {name}>" in common
        assert f"class {name}Gains:" not in common and name in stored.law_digests()


def test_prune_keeps_the_most_recently_used_entries(tmp_path: Path) -> None:
    """Five entries stored, the oldest then reused: pruning to three keeps the reused one and the two newest, and
    removes a temporary folder left for more than a day."""
    import os
    import time

    calls: list[str] = []
    store = tmp_path / "store"
    for k in range(5):
        runner = stored.StoredJobs(_toy_run("assc", calls), store, {f"j{k}": f"k{k}"})
        _call(runner, Job(f"j{k}", "", 1.0), tmp_path / "a", [])
        os.utime(store / f"k{k}" / "manifest.json", (time.time() - 100 + k, time.time() - 100 + k))
    _call(stored.StoredJobs(_toy_run("assc", calls), store, {"j0": "k0"}), Job("j0", "", 1.0), tmp_path / "b", [])
    assert calls == ["j0", "j1", "j2", "j3", "j4"]  # the last call reused k0
    stale = store / ".k9.old"
    stale.mkdir()
    os.utime(stale, (time.time() - 2 * 86400, time.time() - 2 * 86400))
    assert stored.prune(store, keep=3) == 3
    assert sorted(p.name for p in store.iterdir()) == ["k0", "k3", "k4"]
