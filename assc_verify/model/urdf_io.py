"""URDF files: the ones the library ships, example-robot-data's, and checking any URDF before it is read.

The Scorbot-ER's URDF is generated from the paper's numbers by
:func:`assc_verify.robots.scorbot.urdf.scorbot_urdf_xml`.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

from assc_verify.errors import OptionError, UrdfError
from assc_verify.files import read_user_text


def library_urdf(name: str) -> Path:
    """A URDF the library ships (``scorbot_er.urdf``, ``two_link_planar.urdf``): ``urdf/`` or the wheel's copy."""
    here = Path(__file__).resolve()
    candidates = [
        here.parents[2] / "urdf" / name,  # source tree / editable install
        here.parents[1] / "data" / name,  # wheel (force-included copy)
    ]
    for c in candidates:
        if c.is_file():
            return c
    raise UrdfError(str(candidates[0]), f"the packaged {name} is missing; reinstall assc-verify")


def example_robot_data_dir() -> Path:
    """The folder of robot descriptions that the example-robot-data package installs."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:  # pragma: no cover - dependency
        raise UrdfError("example-robot-data", "package not installed") from exc
    marker = "example-robot-data/robots/"
    for f in dist.files or []:
        text = str(f).replace(os.sep, "/")
        if marker in text:
            return Path(str(dist.locate_file(text.split(marker)[0] + marker.rstrip("/"))))
    raise UrdfError("example-robot-data", "no robot descriptions found in the installed package")


def check_urdf_file(path: str | os.PathLike[str], *, require_name: bool = True) -> str:
    """Check that ``path`` is a readable XML file whose root is a (named) ``<robot>``.

    Returns:
        The file's text.

    Raises:
        UrdfError: missing, unreadable, not XML, or not a URDF.
    """
    try:
        text = read_user_text(Path(path), "urdf")
    except OptionError as exc:
        raise UrdfError(str(path), exc.reason) from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = exc.position
        raise UrdfError(str(path), f"malformed XML at line {line}, column {col}") from exc
    if root.tag != "robot":
        raise UrdfError(str(path), f"root element is <{root.tag}>, expected <robot>")
    if require_name and not root.get("name"):
        raise UrdfError(str(path), "<robot> has no name attribute")
    check_urdf_numbers(root, str(path))
    return text


_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
MAGNITUDE = 1e6
"""Largest |number| accepted for a mass [kg], inertia [kg m^2], offset [m] or angle [rad], damping or friction:
far beyond any robot, and small enough that the products of the dynamics stay inside double precision."""
LIMIT_MAGNITUDE = 1e16
"""Largest |number| of a joint limit; shipped robots use 1e16 to mean "unbounded"."""


def _numbers(path: str, where: str, attr: str, text: str | None, count: int) -> list[float] | None:
    """The ``count`` finite numbers of an attribute, None if absent; a UrdfError names anything else."""
    if text is None:
        return None
    parts = text.split()
    try:
        vals = [float(x) for x in parts]
    except ValueError:
        raise UrdfError(path, f"{where}: {attr}={text!r} is not a number") from None
    if len(vals) != count:
        raise UrdfError(path, f"{where}: {attr}={text!r} must have {count} number{'s' if count > 1 else ''}")
    bad = [v for v in vals if not math.isfinite(v)]
    if bad:
        raise UrdfError(path, f"{where}: {attr}={text!r} is not finite")
    top = LIMIT_MAGNITUDE if where.endswith("<limit>") else MAGNITUDE
    if any(abs(v) > top for v in vals):
        raise UrdfError(path, f"{where}: {attr}={text!r} is beyond {top:g} in SI units (no robot part comes near)")
    return vals


def check_urdf_numbers(root: ET.Element, path: str) -> None:
    """Every number a dynamics model reads from the URDF is a finite number, every axis non-zero, every limit ordered.

    Parsers disagree on such input (Pinocchio drops an inertial whose mass is not a number; an
    axis of zero length or a lower limit above the upper one is accepted and shows up later as a
    wrong result), so the library refuses it up front.

    Raises:
        UrdfError: naming the link or joint, the attribute and its text.
    """
    for link in root.iter("link"):
        name = f"link {link.get('name')!r}"
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        if origin is not None:
            _numbers(path, f"{name} <inertial><origin>", "xyz", origin.get("xyz"), 3)
            _numbers(path, f"{name} <inertial><origin>", "rpy", origin.get("rpy"), 3)
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:
            raise UrdfError(path, f"{name} <inertial> has no <mass value=...>")
        _numbers(path, f"{name} <mass>", "value", mass.get("value"), 1)
        inertia = inertial.find("inertia")
        if inertia is None:
            raise UrdfError(path, f"{name} <inertial> has no <inertia>")
        for attr in _INERTIA:
            if inertia.get(attr) is None:
                raise UrdfError(path, f"{name} <inertia> has no {attr}")
            _numbers(path, f"{name} <inertia>", attr, inertia.get(attr), 1)
    for joint in root.iter("joint"):
        name = f"joint {joint.get('name')!r}"
        kind = joint.get("type")
        origin = joint.find("origin")
        if origin is not None:
            _numbers(path, f"{name} <origin>", "xyz", origin.get("xyz"), 3)
            _numbers(path, f"{name} <origin>", "rpy", origin.get("rpy"), 3)
        axis = joint.find("axis")
        if axis is not None and kind not in ("fixed", "floating"):
            xyz = _numbers(path, f"{name} <axis>", "xyz", axis.get("xyz"), 3)
            if xyz is not None and math.sqrt(sum(v * v for v in xyz)) < 1e-12:
                raise UrdfError(path, f"{name} <axis> xyz={axis.get('xyz')!r} has zero length")
        limit = joint.find("limit")
        if limit is not None:
            vals = {
                a: _numbers(path, f"{name} <limit>", a, limit.get(a), 1)
                for a in ("lower", "upper", "effort", "velocity")
            }
            lo, hi = vals["lower"], vals["upper"]
            if kind in ("revolute", "prismatic") and lo is not None and hi is not None and lo[0] > hi[0]:
                raise UrdfError(path, f"{name} <limit> lower={lo[0]:g} is above upper={hi[0]:g}")
        dyn = joint.find("dynamics")
        if dyn is not None:
            for a in ("damping", "friction"):
                _numbers(path, f"{name} <dynamics>", a, dyn.get(a), 1)


UNMODELLED = {
    "mimic": "coupled to another joint: ignored, each is modelled as an independent joint",
    "safety_controller": "soft limits: ignored",
    "calibration": "ignored",
}


def unmodelled_tags(root: ET.Element) -> list[str]:
    """One note per kind of URDF tag that the library does not model, with where it stands."""
    notes = []
    for tag, what in UNMODELLED.items():
        names = [str(j.get("name")) for j in root.iter("joint") if j.find(tag) is not None]
        if names:
            shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
            notes.append(f"<{tag}> on {len(names)} joint{'s' if len(names) > 1 else ''} ({shown}): {what}")
    n_tr = len(root.findall("transmission"))
    if n_tr:
        notes.append(f"<transmission> x{n_tr} (gear ratios, actuators): ignored, not part of the rigid-body model")
    return notes


@contextlib.contextmanager
def captured_c_stderr() -> Iterator[list[str]]:
    """Capture what C/C++ code writes to file descriptor 2 (urdfdom prints its errors there).

    Yields:
        A list that holds the captured text once the block exits.
    """
    out: list[str] = []
    try:
        fd = os.dup(2)
    except OSError:  # pragma: no cover - no fd 2 (embedded interpreter)
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(fd, 2)
            os.close(fd)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))
