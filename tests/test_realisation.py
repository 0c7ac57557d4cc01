"""The map between link inertials and the kappas, and the URDF's realisation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yourdfpy

from assc_verify.errors import ParameterError
from assc_verify.model.inertial import LinkInertial
from assc_verify.robots.scorbot.params import PaperParameters, RealisationChoices
from assc_verify.robots.scorbot.realisation import kappas_from_links, realise, structure_residual


def test_round_trip_reproduces_the_kappas(params: PaperParameters) -> None:
    """realise() then the forward map gives kappa1..kappa7 back to rounding (1e-15 relative)."""
    links = realise(params)
    assert np.abs(kappas_from_links(*links, params) - params.kappa()[:7]).max() <= 1e-15 * 0.011


@pytest.mark.parametrize(
    "choices",
    [RealisationChoices(), RealisationChoices(lc2=0.05, lc3=0.2, sigma_yy2=3e-4, sigma_yy3=2e-4, m1=3.0)],
)
def test_any_admissible_choice_reproduces_the_kappas(params: PaperParameters, choices: RealisationChoices) -> None:
    links = realise(params, choices)
    assert np.allclose(kappas_from_links(*links, params), params.kappa()[:7], rtol=1e-13, atol=0)
    assert all(v == 0.0 for v in structure_residual(links[1], links[2]).values())


def test_urdf_inertials_read_by_yourdfpy_map_to_the_paper_kappas(urdf_path, params: PaperParameters) -> None:
    """Independent parser (yourdfpy) reads the committed URDF; the forward map must give the printed kappas."""
    robot = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False, load_meshes=False)
    links = []
    for name in ("body", "upper_arm", "forearm"):
        inertial = robot.link_map[name].inertial
        links.append(LinkInertial(name, inertial.mass, inertial.origin[:3, 3], inertial.inertia))
        assert np.allclose(inertial.origin[:3, :3], np.eye(3))
    assert np.abs(kappas_from_links(*links, params) - params.kappa()[:7]).max() < 1e-17


def test_paper_table_forces_planar_arm_links(params: PaperParameters) -> None:
    """kappa3 = kappa6 and kappa4 = kappa7 leave zero second moment across the link plane (boundary)."""
    _, upper, fore = realise(params)
    for link in (upper, fore):
        assert link.second_moments[2, 2] == pytest.approx(0.0, abs=1e-18)
        eig = np.linalg.eigvalsh(link.pseudo_inertia)
        assert eig[0] == pytest.approx(0.0, abs=1e-15) and eig[1] > 0
        I = np.diag(link.inertia)
        assert I[0] + I[1] == pytest.approx(I[2], rel=1e-12)  # triangle inequality with equality


def test_a_thicker_table_is_strictly_inside(params: PaperParameters) -> None:
    p = dataclasses.replace(params, kappa6=0.0115, kappa7=0.0065)
    _, upper, fore = realise(p)
    for link in (upper, fore):
        assert np.linalg.eigvalsh(link.pseudo_inertia)[0] > 1e-6


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"kappa6": 0.010}, "S2zz"),  # kappa6 < kappa3: negative second moment
        ({"kappa7": 0.005}, "S3zz"),  # kappa7 < kappa4
        ({"kappa5": 0.005}, "kappa5"),  # too little left for the base body
        ({"kappa1": 0.003}, "kappa1"),  # link 2 would need negative mass with the default lc3
    ],
)
def test_impossible_tables_are_refused_with_the_quantity(params: PaperParameters, changes: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        realise(dataclasses.replace(params, **changes))


def test_structure_residual_sees_offsets() -> None:
    link = LinkInertial("x", 1.0, np.array([0.1, 0.0, 0.02]), np.eye(3) * 1e-3)
    res = structure_residual(link, link)
    assert res["h2z"] == pytest.approx(0.02) and res["S2xz"] == pytest.approx(0.1 * 0.02)
