"""Reference paths, sampling, and the trajectory command."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from assc_verify.cli import main
from assc_verify.errors import OptionError
from assc_verify.robots.scorbot.reference import paper_circle
from assc_verify.robots.scorbot.robot import scorbot
from assc_verify.trajectory import CallablePath, CirclePath, LinePath, sample_times, sample_trajectory


def test_paper_circle_is_eq19_with_time() -> None:
    t = np.array([0.0, 12.5, 25.0, 50.0])
    p, dp, _ = paper_circle().evaluate(t)
    expected = np.column_stack([0.36 + 0.05 * np.sin(0.04 * np.pi * t), 0.05 * np.cos(0.04 * np.pi * t), 0.4 + 0 * t])
    assert np.abs(p - expected).max() < 1e-16
    assert dp[0] == pytest.approx([0.05 * 0.04 * np.pi, 0.0, 0.0])


@given(st.floats(0.0, 100.0))
def test_circle_derivatives_against_differences(t: float) -> None:
    """Analytic velocity and acceleration of a tilted circle vs central differences (1e-7)."""
    c = CirclePath.in_plane(np.array([0.3, 0.0, 0.4]), 0.04, 7.0, np.array([0.2, 0.5, 1.0]), phase=0.3)
    h = 1e-5
    p1, v1, _ = c.evaluate(np.array([t + h]))
    p0, v0, a = c.evaluate(np.array([t - h]))
    _, v, a = c.evaluate(np.array([t]))
    assert np.abs((p1 - p0) / (2 * h) - v).max() < 1e-8
    assert np.abs((v1 - v0) / (2 * h) - a).max() < 1e-7
    assert np.linalg.norm(c.evaluate(np.array([t]))[0] - c.centre) == pytest.approx(0.04)


def test_sample_times_and_shapes() -> None:
    t = sample_times(50.0, 1000.0)
    assert t.size == 50_001 and t[-1] == pytest.approx(50.0)
    tr = sample_trajectory(duration=2.0, rate=10.0, robot=scorbot())
    for name in ("p", "dp", "ddp", "q", "dq", "ddq", "phi", "dphi", "ddphi"):
        assert getattr(tr, name).shape == (21, 3), name
    assert tr.phi[:, 2] == pytest.approx(tr.q[:, 1] + tr.q[:, 2])  # phi3 = q2 + q3
    header, data = tr.csv_rows()
    assert header == ["t", "phi1", "phi2", "phi3", "dphi1", "dphi2", "dphi3", "ddphi1", "ddphi2", "ddphi3"]
    assert data.shape == (21, 10)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"duration": 0.0}, "duration"),
        ({"rate": -1.0}, "rate"),
        ({"rate": np.nan}, "rate"),
        ({"elbow": "left"}, "elbow"),
    ],
)
def test_bad_sampling_options(kwargs: dict, name: str) -> None:
    with pytest.raises(OptionError, match=name):
        sample_trajectory(**kwargs, robot=scorbot())


@pytest.mark.parametrize(
    "bad",
    [
        lambda: CirclePath(np.array([0.3, 0, 0.4]), -0.1, 5.0),
        lambda: CirclePath(np.array([0.3, 0, 0.4]), 0.1, 5.0, u=np.array([1.0, 1.0, 0.0])),
        lambda: LinePath(np.zeros(3), np.ones(2), 1.0),
        lambda: CallablePath(lambda t: (np.zeros((t.size, 3)),)).evaluate(np.zeros(4)),
        lambda: CallablePath(lambda t: (np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)))).evaluate(np.zeros(4)),
    ],
)
def test_bad_paths_raise_option_error(bad) -> None:
    with pytest.raises(OptionError):
        bad()


def test_cli_json_and_csv(capsys, tmp_path) -> None:
    out = tmp_path / "traj.csv"
    code = main(["trajectory", "--rate", "20", "--duration", "10", "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in (
        "n_samples",
        "max_fk_residual",
        "min_singular_value",
        "within_limits",
        "phi_min",
        "phi_max",
        "wall_time_s",
    ):
        assert key in d
    assert d["n_samples"] == 201 and d["within_limits"] is True and d["max_fk_residual"] < 1e-12
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (201, 10)
    assert out.read_text().splitlines()[0] == "t,phi1,phi2,phi3,dphi1,dphi2,dphi3,ddphi1,ddphi2,ddphi3"


@pytest.mark.parametrize(
    "argv",
    [
        ["trajectory", "--rate", "0"],
        ["trajectory", "--duration", "-2"],
        ["trajectory", "--elbow", "sideways"],
        ["trajectory", "--elbow", "down"],  # leaves the shoulder limit: a typed error, exit 2
    ],
)
def test_cli_bad_input_exit_2(capsys, argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(argv))
    err = capsys.readouterr().err
    assert info.value.code == 2 and len(err.strip().splitlines()) == 1


def test_cli_out_is_a_directory(capsys, tmp_path) -> None:
    assert main(["trajectory", "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_another_arm_is_sampled_by_its_ik_nearest_home() -> None:
    """sample_trajectory on the UR5 (not built as the paper's arm): the Fourier series of its Newton IK at the
    samples against Pinocchio's FK of those angles (two computations: CasADi's IK and fit, Pinocchio's FK), to
    1e-9 m; its rates against central differences of the series (h = 1e-5 s), to 1e-6 relative; the smallest
    singular value of the 3 x 6 position Jacobian above the IK's threshold; an elbow branch is refused by name."""
    from assc_verify.kinematics.ik import IKOptions
    from assc_verify.plugins import resolve
    from assc_verify.trajectory import has_paper_structure

    robot = resolve("ur5")
    assert not has_paper_structure(robot) and has_paper_structure(scorbot())
    traj = sample_trajectory(duration=50.0, rate=10.0, robot=robot)
    assert traj.q.shape == (501, 6) and traj.elbow == "nearest home" and traj.within_limits
    assert traj.fk_residual.max() < 1e-9
    assert traj.sigma_min.min() > IKOptions().sigma_tol
    late = sample_trajectory(duration=50.0, rate=10.0, robot=robot)  # deterministic: the same IK, the same series
    np.testing.assert_array_equal(late.q, traj.q)
    from assc_verify.kinematics.references import default_path, fourier_reference

    ref = fourier_reference(robot, default_path(robot))
    h = 1e-5
    qa, qb = ref.numpy(traj.t + h)[0], ref.numpy(traj.t - h)[0]
    np.testing.assert_allclose(traj.dq, (qa - qb) / (2 * h), rtol=1e-6, atol=1e-9)
    with pytest.raises(OptionError, match="elbow='down'"):
        sample_trajectory(duration=1.0, rate=10.0, elbow="down", robot=robot)
