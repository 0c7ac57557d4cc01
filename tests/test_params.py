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


# ----------------------------------------------------------------------------- the registry of bundles
def test_one_registry_feeds_the_assumptions_and_the_parameter_table() -> None:
    """The assumptions list and the report's parameter table are two readers of one registry: a bundle registered
    for the test shows up in both (its assumed field as an assumption, its fields as a table group), and goes
    when it is removed."""
    from dataclasses import dataclass

    from assc_verify import params as P
    from assc_verify.claims.assumptions import assumptions, bundles
    from assc_verify.params import Plausible, param_field, register_bundle
    from assc_verify.report.document import parameter_table

    @dataclass(frozen=True)
    class Extra:
        gain: float = param_field(
            2.0,
            "1",
            "assumed",
            "docs/assumptions.md#simulation",
            "a test gain",
            plausible=Plausible(1.0, 3.0, "linear", "a test range"),
        )

    prefixes = [b.prefix for b in bundles()]
    assert prefixes[:4] == ["model", "joint_limits", "realisation", "scenario"] and prefixes[-1] == "experiment"
    register_bundle("extra_for_test", Extra, "a test group", rank=1000)
    try:
        assert "extra_for_test.gain" in {a.name for a in assumptions()}
        assert any(r["group"] == "a test group" and r["name"] == "gain" for r in parameter_table())
    finally:
        del P._BUNDLES["extra_for_test"]
    assert "extra_for_test.gain" not in {a.name for a in assumptions()}


def test_the_registry_objects_to_a_second_class_under_a_prefix_and_to_a_class_without_units() -> None:
    from dataclasses import dataclass

    from assc_verify.claims.assumptions import bundles
    from assc_verify.params import param_field, register_bundle

    bundles()  # the paper's bundles registered

    @dataclass(frozen=True)
    class NoUnits:
        x: float = 1.0

    @dataclass(frozen=True)
    class Other:
        x: float = param_field(1.0, "1", "paper", "Sec. 3.1", "a test value")

    with pytest.raises(ValueError, match="is PaperParameters already"):
        register_bundle("model", Other, "not the table", rank=10)
    with pytest.raises(ValueError, match="no field has a unit"):
        register_bundle("no_units", NoUnits, "no units", rank=5)
