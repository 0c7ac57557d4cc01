"""Shared fixtures and hypothesis profiles.

Profiles: ``ci`` (default; fits the CI time budget) and ``thorough`` (deep
local runs).  Choose with the HYPOTHESIS_PROFILE environment variable, e.g.
``HYPOTHESIS_PROFILE=thorough pytest``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters
from assc_verify.robots.scorbot.urdf import default_urdf_path, load_scorbot

settings.register_profile(
    "ci", max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("thorough", max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _own_result_store(tmp_path_factory, monkeypatch) -> None:
    """Each test's ``assc-verify report`` stores its jobs' results in a folder of its own (ASSC_VERIFY_RESULTS),
    so that no test reuses what another computed (a test that patches a function would otherwise read a result
    computed without the patch); the compiled code's cache stays shared."""
    monkeypatch.setenv("ASSC_VERIFY_RESULTS", str(tmp_path_factory.mktemp("results")))


@pytest.fixture(scope="session")
def params() -> PaperParameters:
    return PaperParameters()


@pytest.fixture(scope="session")
def limits() -> JointLimits:
    return JointLimits()


@pytest.fixture(scope="session")
def urdf_path() -> Path:
    return default_urdf_path()


@pytest.fixture(scope="session")
def urdf_text(urdf_path: Path) -> str:
    return urdf_path.read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def scorbot() -> RigidBodyModel:
    return load_scorbot()


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture()
def write_urdf(tmp_path: Path):
    """Write URDF text to a temporary file and return its path."""

    def _write(text: str, name: str = "robot.urdf") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write
