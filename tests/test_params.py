"""Parameter bundles: provenance, units and validation."""

from __future__ import annotations

import dataclasses
import math

import pytest

from assc_verify.errors import ParameterError
from assc_verify.params import PROVENANCES, assumed_rows, parameter_rows
from assc_verify.robots.scorbot.params import JointLimits, PaperParameters, RealisationChoices

BUNDLES = [PaperParameters(), JointLimits(), RealisationChoices()]


@pytest.mark.parametrize("bundle", BUNDLES, ids=lambda b: type(b).__name__)
def test_every_field_has_unit_and_provenance(bundle: object) -> None:
    for f in dataclasses.fields(bundle):
        assert f.metadata["unit"], f.name
        assert f.metadata["provenance"] in PROVENANCES, f.name
        assert f.metadata["source"], f.name


def test_paper_values_are_as_printed() -> None:
    p = PaperParameters()
    # after eq. (18): kappa1 = kappa4 = kappa7 = 0.006, kappa2 = 0.002,
    # kappa3 = kappa5 = kappa6 = 0.011, kappa8..10 = 0.52, kappa11 = 0.019, kappa12 = kappa13 = 0.018
    assert p.kappa().tolist() == [
        0.006,
        0.002,
        0.011,
        0.006,
        0.011,
        0.011,
        0.006,
        0.52,
        0.52,
        0.52,
        0.019,
        0.018,
        0.018,
    ]
    assert (p.a1, p.ae, p.a2, p.a3) == (0.35, 0.025, 0.222, 0.222)


def test_assumed_rows_list_gravity_and_realisation_choices() -> None:
    rows = parameter_rows(PaperParameters(), "m") + parameter_rows(RealisationChoices(), "r")
    names = {r["name"] for r in assumed_rows(rows)}
    assert "g" in names and "lc2" in names
    assert "kappa1" not in names


@pytest.mark.parametrize(
    ("field", "value"),
    [("kappa3", -0.011), ("kappa1", 0.0), ("a2", math.nan), ("g", math.inf), ("kappa5", "0.011")],
)
def test_bad_values_are_rejected_with_the_name(field: str, value: object) -> None:
    with pytest.raises(ParameterError) as info:
        PaperParameters(**{field: value})  # type: ignore[arg-type]
    assert field in str(info.value)
    assert isinstance(info.value, ValueError)


def test_joint_limits_must_be_ordered() -> None:
    with pytest.raises(ParameterError, match="q2_lower"):
        JointLimits(q2_lower=1.0, q2_upper=0.5)


def test_as_vector_follows_field_names() -> None:
    p = PaperParameters(kappa3=0.0123)
    v = p.as_vector()
    assert v[PaperParameters.field_names().index("kappa3")] == 0.0123
    assert len(v) == len(PaperParameters.field_names())
