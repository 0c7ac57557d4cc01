"""Inertia audit of any URDF: per declared link, is it a physically possible rigid body?

Links are read as the file declares them (yourdfpy, before any merging of
fixed joints).  Per link: mass, centre of mass, principal inertias about the
centre of mass, the triangle inequality, and the smallest eigenvalue of the
pseudo-inertia J = [[S, h], [h^T, m]] about the link frame (J is positive
semidefinite exactly for physical bodies).  Tolerances are relative to the
link's own scale (its inertia trace and m r^2 with r its COM distance plus
one).  Verdicts:

* ``frame`` — zero mass and zero inertia: a frame, not an error;
* ``point mass`` — positive mass, zero inertia: consistent but degenerate;
* ``consistent`` — J positive definite;
* ``boundary`` — J singular but PSD (e.g. all mass in a plane);
* ``inconsistent: ...`` — negative mass, triangle inequality broken, or J not PSD.

For the whole robot, when Pinocchio can load it (fixed base), the
skew-symmetry of dM/dt - 2C is checked at random states.  A file one parser
rejects and the other accepts is reported, not raised.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify._check import integer, require_type
from assc_verify.errors import OptionError, UrdfError
from assc_verify.model.inertial import LinkInertial
from assc_verify.model.pinocchio_model import RigidBodyModel
from assc_verify.model.urdf_io import captured_c_stderr, check_urdf_file, example_robot_data_dir, unmodelled_tags

REL_TOL = 1e-9


@dataclass(frozen=True)
class LinkAudit:
    """One declared link."""

    name: str
    mass: float
    com: list[float]
    principal_inertias: list[float]
    triangle_ok: bool
    min_pseudo_inertia_eig: float
    physically_consistent: bool
    verdict: str


@dataclass(frozen=True)
class AuditResult:
    """The audit of one URDF (``assc-verify audit --json``)."""

    robot: str
    path: str
    links: list[LinkAudit]
    parsers: dict[str, str]
    skew_max_abs: float | None
    skew_holds: bool | None
    nv: int | None
    notes: list[str] = field(default_factory=list)

    @property
    def n_inconsistent(self) -> int:
        return sum(not link.physically_consistent for link in self.links)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["n_inconsistent"] = self.n_inconsistent
        d["n_links"] = len(self.links)
        return d


def audit_link(name: str, mass: float, com: np.ndarray, inertia: np.ndarray) -> LinkAudit:
    """Audit one link's inertial block (inertia about the COM, in the link frame)."""
    I = 0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T)
    lam = np.sort(np.linalg.eigvalsh(I))
    r2 = float(np.dot(com, com))
    scale = max(abs(float(np.trace(I))), abs(mass) * (r2 + 1.0), 1e-300)
    tol = REL_TOL * scale
    J = LinkInertial(name, mass, com, I).pseudo_inertia
    jmin = float(np.linalg.eigvalsh(J)[0])
    triangle = bool(lam[0] + lam[1] >= lam[2] - tol and lam[0] >= -tol)
    zero_I = bool(np.abs(I).max() <= tol)
    if abs(mass) <= tol and zero_I:
        verdict, ok = "frame (no mass, no inertia)", True
    elif mass < -tol:
        verdict, ok = "inconsistent: negative mass", False
    elif abs(mass) <= tol:  # a non-negative density with zero integral has zero second moments
        verdict, ok = "inconsistent: zero mass with non-zero rotational inertia", False
    elif mass > tol and zero_I:
        verdict, ok = "point mass: consistent but degenerate", True
    elif not triangle:
        verdict, ok = "inconsistent: triangle inequality broken", False
    elif jmin < -tol:
        verdict, ok = "inconsistent: pseudo-inertia not positive semidefinite", False
    elif jmin <= tol:
        verdict, ok = "boundary: consistent, pseudo-inertia singular (degenerate mass distribution)", True
    else:
        verdict, ok = "consistent", True
    return LinkAudit(name, float(mass), [float(c) for c in com], lam.tolist(), triangle, jmin, ok, verdict)


def robot_urdf(name: str) -> Path:
    """The URDF of an example-robot-data robot.

    ``name`` is a file stem (``ur5_robot``, ``talos_full_v2``), with or without ``.urdf``, or,
    where two files share a stem, ``package/stem`` with the package folder
    (``anymal_b_simple_description/anymal``); :func:`robot_names` lists a name for every file.

    Raises:
        OptionError: unknown name (listing the available ones) or an ambiguous one (listing the candidates).
    """
    require_type("name", name, str, "a robot name (str)")
    preferred, every = _robot_table()
    key = name[:-5] if name.endswith(".urdf") else name
    if key in every:
        return every[key]
    ambiguous = sorted(n for n in preferred if "/" in n and n.split("/")[-1] == key)
    if ambiguous:
        raise OptionError("robot", name, "is ambiguous; candidates: " + ", ".join(ambiguous))
    raise OptionError("robot", name, "unknown; available: " + ", ".join(sorted(preferred)))


def _robot_table() -> tuple[dict[str, Path], dict[str, Path]]:
    """(preferred names, every accepted name) of the URDFs that example-robot-data ships.

    The preferred name is the file stem where it is unique and ``package/stem`` where two files
    share it; every file is also reachable as ``package/stem``.
    """
    root = example_robot_data_dir()
    files = sorted(root.rglob("*.urdf"))
    stems: dict[str, list[Path]] = {}
    for f in files:
        stems.setdefault(f.stem, []).append(f)
    preferred: dict[str, Path] = {}
    every: dict[str, Path] = {}
    for f in files:
        qualified = f"{f.relative_to(root).parts[0]}/{f.stem}"
        every[qualified] = f
        if len(stems[f.stem]) == 1:
            preferred[f.stem] = every[f.stem] = f
        else:
            preferred[qualified] = f
    return preferred, every


def robot_names() -> list[str]:
    """One name for every URDF that example-robot-data ships (the stem, or package/stem where stems clash)."""
    return sorted(_robot_table()[0])


def _links_yourdfpy(path: Path) -> list[tuple[str, float, np.ndarray, np.ndarray]]:
    import yourdfpy

    with captured_c_stderr():
        robot = yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False, build_collision_scene_graph=False
        )
    out = []
    for link in robot.robot.links:
        inert = link.inertial
        if inert is None:
            out.append((link.name, 0.0, np.zeros(3), np.zeros((3, 3))))
            continue
        T = np.eye(4) if inert.origin is None else np.asarray(inert.origin, dtype=float)
        R, c = T[:3, :3], T[:3, 3]
        I = np.zeros((3, 3)) if inert.inertia is None else np.asarray(inert.inertia, dtype=float)
        out.append((link.name, float(inert.mass or 0.0), c, R @ I @ R.T))
    return out


def _links_xml(root: ET.Element) -> list[tuple[str, float, np.ndarray, np.ndarray]]:
    """Every declared link's inertial as the file states it (numbers already checked by check_urdf_file).

    Used when yourdfpy rejects a file, so that the audit still lists each link once under its own
    name (Pinocchio's bodies would merge fixed links).
    """
    import pinocchio as pin

    out = []
    for link in root.iter("link"):
        inert = link.find("inertial")
        if inert is None:
            out.append((str(link.get("name")), 0.0, np.zeros(3), np.zeros((3, 3))))
            continue
        origin = inert.find("origin")
        attrs = origin.attrib if origin is not None else {}
        xyz = [float(v) for v in attrs.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in attrs.get("rpy", "0 0 0").split()]
        mass = float(inert.find("mass").get("value"))  # type: ignore[union-attr,arg-type]
        a = {k: float(inert.find("inertia").get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}  # type: ignore[union-attr,arg-type]
        I = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]])
        R = pin.rpy.rpyToMatrix(np.array(rpy))
        out.append((str(link.get("name")), mass, np.array(xyz), R @ I @ R.T))
    return out


def inconsistent_links(path: str | Path) -> list[LinkAudit]:
    """The declared links of a URDF that no rigid body can have (negative mass, zero mass with rotational
    inertia, a broken triangle inequality, an indefinite pseudo-inertia), by the audit's own test.

    Raises:
        UrdfError: the file is missing, unreadable or not a URDF.
    """
    root = ET.fromstring(check_urdf_file(Path(path), require_name=False))
    audits = (audit_link(*link) for link in _links_xml(root))
    return [a for a in audits if not a.physically_consistent]


def skew_residual(
    Mdot: np.ndarray, C: np.ndarray, M: np.ndarray, dq: np.ndarray, rtol: float = 1e-9
) -> tuple[float, bool]:
    """Property 2 at N states: (max |N + N^T| with N = dM/dt - 2C, whether it is within tolerance).

    The tolerance is ``rtol`` times the model's own scale of dM/dt: the larger of the largest
    |dM/dt| seen and the largest |M| times the largest |dq| (dM/dq has the units and the size of
    M per radian).  The second term is the floor that keeps a robot whose dM/dt happens to be
    ~0 at the sampled states from failing on rounding.
    """
    S = Mdot - 2.0 * C
    S = S + np.swapaxes(S, -1, -2)
    residual = float(np.abs(S).max())
    scale = max(float(np.abs(Mdot).max()), float(np.abs(M).max()) * float(np.abs(dq).max()))
    return residual, bool(residual <= rtol * max(scale, 1e-300))


def audit_urdf(path: str | Path, *, robot: str | None = None, samples: int = 50, seed: int = 0) -> AuditResult:
    """Audit every declared link of a URDF, and the skew-symmetry of the whole robot where Pinocchio loads it.

    Raises:
        UrdfError: the file is missing, unreadable, not XML, not a URDF, or neither parser can read it.
    """
    require_type("path", path, (str, Path), "a URDF file path (str or Path)")
    if str(path) == "":
        raise UrdfError("''", "empty path")
    if robot is not None:
        require_type("robot", robot, str)
    integer("samples", samples, 1, 100_000, "random states of the skew-symmetry check")
    integer("seed", seed, 0)
    p = Path(path)
    text = check_urdf_file(p, require_name=False)  # an unnamed robot is for the parsers to judge and report
    root = ET.fromstring(text)
    parsers: dict[str, str] = {}
    notes: list[str] = unmodelled_tags(root)
    links: list[LinkAudit] = []
    try:
        for name, m, c, I in _links_yourdfpy(p):
            links.append(audit_link(name, m, c, I))
        parsers["yourdfpy"] = "ok"
    except Exception as exc:  # noqa: BLE001 - a parser's failure is a finding, reported below
        parsers["yourdfpy"] = f"rejected: {exc.__class__.__name__}: {str(exc)[:160]}"
    skew = holds = None
    nv = None
    try:
        rb = RigidBodyModel.from_urdf(p)
        parsers["pinocchio"] = "ok"
        nv = rb.nv
        if rb.nv > 0:
            rng = np.random.default_rng(seed)
            lo, hi = rb.lower, rb.upper
            bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo > 1e3)
            lo, hi = np.where(bad, -np.pi, lo), np.where(bad, np.pi, hi)
            if rb.nq == rb.nv:
                q = rng.uniform(lo, hi, (samples, rb.nq))
                dq = rng.uniform(-1.0, 1.0, (samples, rb.nv))
                skew, holds = skew_residual(rb.mass_matrix_dot(q, dq), rb.coriolis_matrix(q, dq), rb.mass_matrix(q), dq)
            else:
                notes.append("joints with nq != nv (floating or planar): skew-symmetry check skipped")
    except UrdfError as exc:
        parsers["pinocchio"] = f"rejected: {exc.reason[:200]}"
    if not root.get("name"):
        notes.append("<robot> has no name attribute (the URDF specification requires one)")
    if parsers["yourdfpy"] != "ok" and parsers.get("pinocchio") != "ok":
        raise UrdfError(
            str(p), f"neither parser reads it (yourdfpy: {parsers['yourdfpy']}; Pinocchio: {parsers['pinocchio']})"
        )
    if parsers["yourdfpy"] != "ok":  # read the declared links from the XML itself
        notes.append("links read from the file's XML, since yourdfpy rejected it")
        links = [audit_link(name, m, c, I) for name, m, c, I in _links_xml(root)]
    name = robot or root.get("name") or p.stem
    return AuditResult(name, str(p), links, parsers, skew, holds, nv, notes)
