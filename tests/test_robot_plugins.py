"""Robots as plug-ins: the entry points of ``assc_verify.robots``, the one resolution of a robot's name
(:func:`assc_verify.plugins.resolve`), the robot a result carries, and the worked example plug-in of
docs/examples/robot_plugin installed with pip and run by every command and the pytest plugin."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from assc_verify import plugins
from assc_verify.errors import ArgumentTypeError, OptionError, UserModelError
from assc_verify.robot import RobotPlugin, load_robot, require_robot
from assc_verify.robots.scorbot.params import PaperParameters
from assc_verify.robots.scorbot.robot import scorbot

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "docs" / "examples" / "robot_plugin"


def test_the_scorbot_is_found_as_an_entry_point_and_is_the_default() -> None:
    found = {p.name: p for p in plugins.installed()}
    assert found["scorbot"].target == "assc_verify.robots.scorbot.plugin:PLUGIN"
    assert plugins.DEFAULT_ROBOT == "scorbot"
    # two computations of the paper's robot, by its plug-in and by its factory, have the same model digest
    assert plugins.resolve("scorbot").digest == scorbot().digest == plugins.default_robot().digest


def test_the_librarys_urdf_by_path_is_the_papers_robot_and_another_urdf_is_a_bare_robot() -> None:
    paper = plugins.resolve(str(ROOT / "urdf" / "scorbot_er.urdf"))
    assert paper.task is not None and paper.digest == scorbot().digest  # owned by the Scorbot plug-in
    arm = plugins.resolve(str(ROOT / "urdf" / "two_link_planar.urdf"))
    assert arm.n == 2 and arm.task is None and plugins.robot_plugin(arm) is None
    assert plugins.robot_plugin(paper) is not None and plugins.robot_plugin(paper).name == "scorbot"
    assert plugins.resolve("ur5").n == 6  # an example-robot-data name keeps working


def test_an_unknown_robot_is_refused_naming_it_and_a_robot_passes_as_itself() -> None:
    with pytest.raises(OptionError, match=r"no_such_arm.*is no robot plug-in \(scorbot\) and unknown; available: "):
        plugins.resolve("no_such_arm")  # the plug-ins and example-robot-data's names, both listed
    with pytest.raises(OptionError, match="no such URDF file"):
        plugins.resolve("missing/arm.urdf")
    with pytest.raises(ArgumentTypeError, match="robot"):
        plugins.resolve(3.0)  # type: ignore[arg-type]
    arm = load_robot(ROOT / "urdf" / "two_link_planar.urdf")
    assert plugins.resolve(arm) is arm
    with pytest.raises(OptionError, match="no robot plug-in of that name"):
        plugins.plugin("two_link_planar")


def test_the_core_takes_a_robot_and_names_what_it_got_instead() -> None:
    from assc_verify.simulation.run import simulate

    with pytest.raises(ArgumentTypeError, match="Robot"):
        require_robot(None)
    with pytest.raises(ArgumentTypeError, match="'ur5'"):
        simulate("assc", robot="ur5")  # type: ignore[arg-type]  # a name is resolved at the edge, not here
    with pytest.raises(TypeError):
        simulate("assc")  # type: ignore[call-arg]  # no default robot below the edge


def test_a_plugin_name_must_be_a_word_and_its_functions_callable() -> None:
    with pytest.raises(OptionError, match="name"):
        RobotPlugin("two link", scorbot)
    with pytest.raises(ArgumentTypeError, match="build"):
        RobotPlugin("arm", "scorbot")  # type: ignore[arg-type]
    with pytest.raises(ArgumentTypeError, match="owns"):
        RobotPlugin("arm", scorbot, owns=1)  # type: ignore[arg-type]


@pytest.fixture
def fake_plugins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    """Entry points of broken plug-ins beside the Scorbot's, from a module in a temporary folder."""
    (tmp_path / "broken_robots.py").write_text(
        textwrap.dedent(
            """
            from assc_verify.robot import RobotPlugin

            def not_a_robot():
                return 42

            def fails():
                raise RuntimeError("the URDF went missing")

            misnamed = RobotPlugin("other_name", not_a_robot)
            number = 7

            def arm():
                return load_robot(URDF, name="bad_parts")

            bad_parts = RobotPlugin("bad_parts", arm, parts=lambda: 1 / 0)
            """
        ).replace("from assc_verify.robot import RobotPlugin", "from assc_verify.robot import RobotPlugin, load_robot")
        + f"\nURDF = {str(ROOT / 'urdf' / 'two_link_planar.urdf')!r}\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    group = plugins.GROUP
    eps = (
        metadata.EntryPoint("scorbot", "assc_verify.robots.scorbot.plugin:PLUGIN", group),
        metadata.EntryPoint("not_a_robot", "broken_robots:not_a_robot", group),
        metadata.EntryPoint("fails", "broken_robots:fails", group),
        metadata.EntryPoint("misnamed", "broken_robots:misnamed", group),
        metadata.EntryPoint("number", "broken_robots:number", group),
        metadata.EntryPoint("no_module", "no_such_module_here:plugin", group),
        metadata.EntryPoint("bad_parts", "broken_robots:bad_parts", group),
    )
    monkeypatch.setattr(plugins, "_entry_points", lambda: tuple(sorted(eps, key=lambda e: e.name)))
    plugins._load.cache_clear()
    yield
    plugins._load.cache_clear()


@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("not_a_robot", "returned a int, not a Robot"),
        ("fails", "RuntimeError: the URDF went missing"),
        ("misnamed", "named 'other_name'"),
        ("number", "is a int; expected a RobotPlugin"),
        ("no_module", "ModuleNotFoundError"),
    ],
)
@pytest.mark.usefixtures("fake_plugins")
def test_a_broken_plugin_is_bad_input_that_names_it(name: str, says: str) -> None:
    with pytest.raises(UserModelError, match=f"robot plug-in.*{name}") as err:
        plugins.resolve(name)
    assert says in str(err.value)
    # `assc-verify robots` lists it with the reason, beside the plug-ins that build
    rows = {r["name"]: r for r in plugins.describe()}
    assert says in rows[name]["error"] and rows["scorbot"]["joints"] == 3


@pytest.mark.usefixtures("fake_plugins")
def test_a_plugin_whose_parts_fail_is_bad_input_and_a_bare_urdf_brings_none() -> None:
    arm = plugins.resolve("bad_parts")
    assert plugins.robot_plugin(arm) is not None
    with pytest.raises(UserModelError, match="listing its parts raised ZeroDivisionError"):
        plugins.plugin_parts(arm)
    assert plugins.plugin_parts(load_robot(ROOT / "urdf" / "two_link_planar.urdf")) == ()
    assert plugins.plugin_parts(scorbot()) == ()  # the Scorbot's extras are its sections, not parts


def test_a_name_registered_twice_by_two_targets_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    group = plugins.GROUP
    eps = (metadata.EntryPoint("arm", "a:plugin", group), metadata.EntryPoint("arm", "b:plugin", group))
    monkeypatch.setattr(plugins, "_entry_points", lambda: eps)
    with pytest.raises(OptionError, match="registered twice"):
        plugins.installed()
    with pytest.raises(OptionError, match="registered twice"):  # and asked for by name: neither is picked
        plugins.plugin("arm")


def test_a_result_carries_its_robot_and_is_read_only_with_it() -> None:
    from assc_verify.simulation import Scenario
    from assc_verify.simulation.metrics import compute_metrics, wrist_paths
    from assc_verify.simulation.run import simulate

    paper = scorbot()
    run = simulate("ctc", Scenario(duration=0.2, convergence_time=0.1, load_time=0.1), robot=paper)
    assert run.result.robot == (paper.name, paper.digest)
    assert run.summary()["robot"] == {"name": paper.name, "digest": paper.digest}
    # the same table gives the same digest; a changed one (g) another, and that robot cannot read the run
    assert scorbot(params=PaperParameters()).digest == paper.digest
    other = scorbot(params=PaperParameters(g=9.7))
    assert other.digest != paper.digest
    with pytest.raises(OptionError, match="not the robot this run ran on"):
        compute_metrics(run.result, robot=other)
    with pytest.raises(OptionError, match="not the robot this run ran on"):
        wrist_paths(run.result, load_robot("ur5"))


def test_a_urdf_robot_travels_to_a_worker_process_with_its_model() -> None:
    import pickle

    ur5 = load_robot("ur5")
    back = pickle.loads(pickle.dumps(ur5))
    assert back.digest == ur5.digest
    q, dq = np.linspace(-1, 1, 6), np.linspace(0.5, -0.5, 6)
    a, b = ur5.dynamics.numpy_terms(q, dq), back.dynamics.numpy_terms(q, dq)
    # the model rebuilt from its Pinocchio model against the original: the same terms to rounding (1e-12)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)


def test_robots_command_lists_the_installed_plugins() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "assc_verify.cli", "robots", "--json"], capture_output=True, text=True, check=False
    )
    assert out.returncode == 0, out.stderr
    listed = json.loads(out.stdout)
    assert listed["default"] == "scorbot"
    row = {r["name"]: r for r in listed["plugins"]}["scorbot"]
    assert row["joints"] == 3 and row["digest"] == scorbot().digest


# ----------------------------------------------------------------------------- the worked example, installed
@pytest.fixture(scope="module")
def installed_example(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """docs/examples/robot_plugin installed with pip (into a folder of its own, on PYTHONPATH), offline."""
    target = tmp_path_factory.mktemp("site")
    build = tmp_path_factory.mktemp("build")
    # pip builds in place from a copy: the repository's example folder stays clean
    import shutil

    src = build / "robot_plugin"
    shutil.copytree(EXAMPLE, src)
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation", "--target"]
    done = subprocess.run([*cmd, str(target), str(src)], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(target), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _cli(env: dict[str, str], *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "assc_verify.cli", *args], capture_output=True, text=True, env=env, cwd=cwd, check=False
    )


def test_the_example_plugin_installed_with_pip_runs_every_command(installed_example, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    env = installed_example
    listed = json.loads(_cli(env, "robots", "--json").stdout)
    row = {r["name"]: r for r in listed["plugins"]}["two_link"]
    assert row["joints"] == 2 and row["distribution"].startswith("assc-two-link")
    sim = _cli(env, "simulate", "--controller", "assc", "--robot", "two_link", "--duration", "2", "--json")
    assert sim.returncode == 0, sim.stderr
    assert json.loads(sim.stdout)["robot"]["name"] == "two_link"
    stab = _cli(env, "stability", "--robot", "two_link", "--examples", "30", "--skip-sampled", "--json")
    assert stab.returncode in (0, 1), stab.stderr  # 1: a counterexample found is a finding, not a failure
    assert json.loads(stab.stdout)["robot"]["name"] == "two_link"
    rep = _cli(env, "report", "--robot", "two_link", "--duration", "4", "--out", str(tmp_path / "rep"))
    assert rep.returncode in (0, 1), rep.stderr
    results = json.loads(next((tmp_path / "rep").rglob("results.json")).read_text())
    assert results["claims"] and results["robot"]["name"] == "two_link" and results["robot"]["joints"] == 2
    # the paper's report on the plug-in's robot: every section, the emulated rig and the generated C too
    assert list(results["sections"])[:7] == [
        "model", "parameters", "trajectory", "simulation", "stability", "experiment", "embedded",
    ]  # fmt: skip
    verdict = {c["id"]: c["verdict"] for c in results["claims"]}
    assert {"exp.assc_tracks_better", "exp.period_stable", "emb.stm32_budget", "emb.single_precision"} <= set(verdict)
    assert verdict["exp.error_bounds"] == "not checkable"  # the paper's bounds are its three joints'
    assert results["sections"]["experiment"]["map"]["max_error"] and results["sections"]["embedded"]["checks"]
    # the plug-in's own claim, judged on its robot beside the library's: |G_1(0)| = g (1 kg 0.25 m + 0.8 kg 0.7 m)
    own = {c["id"]: c for c in results["claims"]}["two_link.holds_stretched"]
    assert own["verdict"] == "confirmed"
    assert own["margin"] == pytest.approx(10.0 - 9.81 * (0.25 + 0.8 * 0.7), rel=1e-9)


def test_the_example_plugin_is_the_pytest_plugins_robot(installed_example, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "test_arm.py").write_text(
        "def test_arm(robot):\n    assert robot.name == 'two_link' and robot.n == 2\n", encoding="utf-8"
    )
    cmd = ["-q", "-p", "no:cacheprovider", "-n", "0", "--assc-robot", "two_link", "test_arm.py"]
    out = subprocess.run(
        [sys.executable, "-m", "pytest", *cmd],
        capture_output=True,
        text=True,
        env=installed_example,
        cwd=tmp_path,
        check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "1 passed" in out.stdout
