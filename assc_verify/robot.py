"""A robot, resolved once at the edge: its Pinocchio model, tool frame, limits, angle map and dynamics model.

The command line, the report and the pytest plugin turn a name or a file into a :class:`Robot` in one place,
:func:`assc_verify.plugins.resolve` (a robot plug-in's name, an example-robot-data name or a URDF path), and hand
it down; the numerical modules take the value (checked by :func:`require_robot`) and never read files or pick a
robot themselves.  A robot plug-in is a :class:`RobotPlugin` registered under the entry-point group
``assc_verify.robots``; :func:`load_robot` builds a robot from any URDF.

* **Which joints move.** Every revolute joint moves unless the caller locks
  it, and so does every continuous joint: a revolute joint without limits
  (:func:`assc_verify.model.pinocchio_model.revolute_copies`, one angle each);
  every other joint (a Panda's prismatic fingers, a mimic joint) is locked at
  its stated value, 0 by default.
  Locking is Pinocchio's ``buildReducedModel``: the locked bodies are merged
  into their parents at that configuration.  The moving joints must form a
  serial chain from the base.
* **Tool frame.** The frame named by the caller, else the last frame that
  hangs from the last moving joint (``tool0`` on the UR5).
* **Angle map.** The coordinates the dynamics model is written in, phi = T q
  (:class:`AngleMap`); the identity unless the model says otherwise (a plug-in
  may give its own, as the paper's Scorbot-ER gives its absolute angles).
* **Dynamics model.** By default the URDF's rigid-body model in CasADi
  (:class:`assc_verify.dynamics.urdf.UrdfDynamics`); the paper's robot
  carries eq. (18) instead.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from assc_verify._check import finite_array, real_number
from assc_verify.dynamics import DynamicsModel
from assc_verify.errors import OptionError, StructureError
from assc_verify.model.angle_map import AngleMap
from assc_verify.model.pinocchio_model import UNBOUNDED, RigidBodyModel

Array = NDArray[np.float64]

ALIASES = {"ur5": "ur5_robot", "ur3": "ur3_robot", "ur10": "ur10_robot", "panda": "panda"}
"""Short names accepted besides example-robot-data's file stems."""

HOME_POSES = {
    "ur5_robot": (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0),
    "ur3_robot": (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0),
    "ur10_robot": (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0),
    "panda": (0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4),
    "two_link_planar": (np.pi / 4, -np.pi / 2),
    "kinova": (4.80, 2.92, 1.00, 4.20, 1.44, 1.32),
}
"""Home poses (assumed: the tool in front of the base, elbow bent, wrist away from singularity) by file stem;
other robots default to the middle of their joint limits (zero where the limits are missing or symmetric).
The Kinova Jaco 2 (six joints) takes the arm's documented home position; the middle of its limits holds it
straight up, where the circle's inverse kinematics does not converge."""


def joint_box(lower: Any, upper: Any) -> tuple[Array, Array]:
    """Joint limits as a box [rad]: each joint without limits (an infinite bound, or one of magnitude
    :data:`~assc_verify.model.pinocchio_model.UNBOUNDED` or more, what shipped URDFs write for none) over one turn,
    [-pi, pi]: a revolute joint's rigid-body terms are periodic in its angle with period 2 pi, so one turn holds
    every value they take."""
    lo, hi = np.asarray(lower, dtype=float).copy(), np.asarray(upper, dtype=float).copy()
    free = ~(np.abs(lo) < UNBOUNDED) | ~(np.abs(hi) < UNBOUNDED)
    lo[free], hi[free] = -np.pi, np.pi
    return lo, hi


@dataclass(frozen=True)
class Robot:
    """A fixed-base serial revolute robot and the model of its dynamics.

    Attributes:
        name: short name (the example-robot-data name or the file stem).
        source: the URDF file.
        rigid_body: the Pinocchio model of the moving joints (locked joints merged).
        joint_names: the moving joints, base to tip.
        locked: locked joint -> value it is locked at [rad or m].
        tool_frame: the frame whose position the tasks use.
        lower, upper: joint position limits [rad], (n,); -inf and inf for a joint without limits (a continuous
            joint, or a URDF limit of magnitude :data:`~assc_verify.model.pinocchio_model.UNBOUNDED` or more).
        velocity_limit: joint rate limits [rad/s], (n,).
        angle_map: phi = T q, the dynamics model's coordinates.
        dynamics: the nominal dynamics model (in phi).
        home: a home pose q [rad], (n,) (the tasks start near it; the redundant IK stays close to it).
        notes: what was decided while loading (locked joints, defaults).
        task: the workspace path the commands follow on this robot by default (the paper's circle, eq. 19,
            for the paper's robot); None: the paper's circle moved to the tool at the home pose
            (:func:`assc_verify.kinematics.references.default_path`); a robot with a task starts its runs at
            the scenario's phi(0), any other 0.05 rad from its reference.
        reference: (path, elbow) -> the joint reference of a path through a closed-form IK
            (:class:`~assc_verify.kinematics.references.ReferenceSource`), or None where it has none for
            that path; None: the robot has no closed form, and the engines take the Fourier series of its
            Newton IK (:func:`~assc_verify.kinematics.references.fourier_reference`).
        reach: a closed form that says why a point is out of reach (``reach_reason(p) -> str | None``), which
            the path IK quotes when it fails (:class:`~assc_verify.kinematics.ik.PathIK`), or None.
    """

    name: str
    source: str
    rigid_body: RigidBodyModel
    joint_names: tuple[str, ...]
    locked: dict[str, float]
    tool_frame: str
    lower: Array
    upper: Array
    velocity_limit: Array
    angle_map: AngleMap
    dynamics: DynamicsModel
    home: Array = field(default_factory=lambda: np.zeros(0))
    notes: tuple[str, ...] = field(default=())
    task: Any = None
    reference: Any = None
    reach: Any = None

    @property
    def n(self) -> int:
        """Number of moving joints."""
        return len(self.joint_names)

    @property
    def pinocchio_model(self) -> pin.Model:
        """A copy of the reduced Pinocchio model."""
        return self.rigid_body.model

    def tool_position(self, q: Array) -> Array:
        """Position of the tool frame in the base frame at joint angles q, (3,) [m]."""
        m = self.rigid_body.model
        d = m.createData()
        fid = m.getFrameId(self.tool_frame)
        pin.framesForwardKinematics(m, d, finite_array("q", q, last=self.n))
        return np.array(d.oMf[fid].translation)

    @property
    def unbounded(self) -> tuple[str, ...]:
        """The joints without limits (infinite bounds)."""
        free = ~np.isfinite(self.lower) | ~np.isfinite(self.upper)
        return tuple(name for name, f in zip(self.joint_names, free, strict=True) if f)

    def joint_box(self) -> tuple[Array, Array]:
        """The joint limits as a box [rad], each joint without limits over one turn [-pi, pi] (:func:`joint_box`)."""
        return joint_box(self.lower, self.upper)

    @functools.cached_property
    def digest(self) -> str:
        """A digest of the robot's model (16 hex digits): its URDF's bytes, the moving and locked joints, the
        tool frame, the angle map, the limits and the dynamics model's name and nominal parameters.  Two robots
        with the same digest have the same model; a result carries it (with :attr:`name`) so that it can be
        checked against the robot it is read with."""
        h = hashlib.sha256()
        try:
            h.update(Path(self.source).read_bytes())
        except OSError:  # a model built without a file on disk: its structure alone
            h.update(self.source.encode())
        for part in (self.joint_names, sorted(self.locked.items()), self.tool_frame, self.dynamics.name):
            h.update(repr(part).encode())
        for a in (self.angle_map.T, self.lower, self.upper, np.asarray(self.dynamics.nominal, dtype=float)):
            h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
        return h.hexdigest()[:16]

    def describe(self) -> str:
        """One line: name, joints, tool frame, what is locked."""
        locked = ", ".join(f"{k}={v:g}" for k, v in self.locked.items()) or "none"
        return f"{self.name}: {self.n} joints ({', '.join(self.joint_names)}), tool {self.tool_frame}, locked {locked}"


def require_robot(robot: Any, name: str = "robot") -> Robot:
    """``robot`` itself, checked to be a :class:`Robot`: the numerical functions take the robot they run on and
    choose none (a name or a file is resolved at the edge, :func:`assc_verify.plugins.resolve`).

    Raises:
        ArgumentTypeError: ``robot`` is not a :class:`Robot` (None included).
    """
    if not isinstance(robot, Robot):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError(
            name, robot, "a Robot (assc_verify.plugins.resolve('scorbot'), or assc_verify.robot.load_robot(urdf))"
        )
    return robot


@dataclass(frozen=True)
class RobotPlugin:
    """A robot as a plug-in: what a package registers under the entry-point group ``assc_verify.robots``.

    Attributes:
        name: the robot's name, as ``--robot NAME`` takes it (letters, digits, ``_`` and ``-``).
        build: ``build() -> Robot``, the robot (:func:`load_robot` of the package's URDF, with its own dynamics
            model, angle map, home pose or task where it has them).
        description: one line for ``assc-verify robots``.
        owns: ``owns(path) -> bool``, whether a URDF path given as ``--robot`` is this robot's own file (it then
            builds as :attr:`build` does, not as a bare URDF), or None.
        parts: ``parts() -> sequence of assc_verify.claims.Part``: the robot's own claims, judged on it in the
            report beside the library's, or None.
    """

    name: str
    build: Callable[[], Robot]
    description: str = ""
    owns: Callable[[Path], bool] | None = None
    parts: Callable[[], Sequence[Any]] | None = None

    def __post_init__(self) -> None:
        import re

        if not isinstance(self.name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", self.name):
            raise OptionError("name", self.name, "a robot plug-in's name is letters, digits, '_' and '-'")
        for what in ("build", "owns", "parts"):
            fn = getattr(self, what)
            if (fn is not None or what == "build") and not callable(fn):
                from assc_verify.errors import ArgumentTypeError

                raise ArgumentTypeError(what, fn, f"a function (the plug-in {self.name}'s {what})")


def resolve_urdf(robot: str | os.PathLike[str]) -> tuple[str, Path]:
    """(name, URDF path) from a file path or an example-robot-data name (:data:`ALIASES` accepted).

    Raises:
        OptionError: neither an existing ``.urdf`` file nor a known robot name.
    """
    from assc_verify.model.audit import robot_urdf

    text = os.fspath(robot)
    path = Path(text)
    if text.endswith(".urdf") or os.sep in text:
        if not path.is_file():
            raise OptionError("robot", text, "no such URDF file")
        return path.stem, path
    return text, robot_urdf(ALIASES.get(text, text))


def _mimic_joints(path: Path) -> dict[str, str]:
    """Joints of the URDF coupled to another by ``<mimic>``: name -> the joint it follows."""
    import xml.etree.ElementTree as ET

    from assc_verify.files import read_user_text

    root = ET.fromstring(read_user_text(path, "robot"))
    out = {}
    for j in root.iter("joint"):
        mimic = j.find("mimic")
        if mimic is not None:
            out[j.get("name", "")] = mimic.get("joint", "?")
    return out


def _tool_frame(model: pin.Model, requested: str | None) -> str:
    if requested is not None:
        if not model.existFrame(requested):
            names = ", ".join(f.name for f in model.frames if f.parentJoint == model.njoints - 1)
            raise OptionError("tool_frame", requested, f"no such frame; frames on the last joint: {names}")
        return requested
    last = [f.name for f in model.frames if f.parentJoint == model.njoints - 1]
    return last[-1]


def load_robot(
    robot: str | os.PathLike[str],
    *,
    locked: dict[str, float] | None = None,
    tool_frame: str | None = None,
    angle_map: AngleMap | None = None,
    dynamics: DynamicsModel | None = None,
    gravity: float = 9.81,
    name: str | None = None,
) -> Robot:
    """Build a :class:`Robot` from a URDF file or an example-robot-data name.

    Args:
        robot: a ``.urdf`` path, or a name as ``assc-verify audit --robot`` takes (``ur5``, ``panda``, ...).
        locked: joints to lock, name -> value [rad or m]; joints that are not
            1-DoF revolute are locked at 0 unless given here.
        tool_frame: the task frame (default: the last frame on the last moving joint).
        angle_map: phi = T q of the dynamics model (default identity).
        dynamics: the nominal dynamics model (default: the URDF's rigid-body model in CasADi).
        gravity: along -z [m/s^2].
        name: the robot's name (default: the example-robot-data name or the file's stem).

    Raises:
        OptionError: unknown robot, joint or frame.
        UrdfError, StructureError: a bad file, or moving joints that are not a serial revolute chain.
    """
    from assc_verify.dynamics.rigid_body import joint_axes
    from assc_verify.dynamics.urdf import UrdfDynamics

    label = name
    name, path = resolve_urdf(robot)
    full = RigidBodyModel.from_urdf(path)
    full.set_gravity(gravity)
    m = full.model
    if locked is not None and not isinstance(locked, dict):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("locked", locked, "a dict joint name -> value")
    given = {j: real_number(f"locked[{j!r}]", v) for j, v in (locked or {}).items()}
    for j in given:
        if not m.existJointName(j):
            raise OptionError("locked", j, f"no such joint in {path.name}")
    notes: list[str] = list(full.notes)
    mimics = _mimic_joints(path)
    lock_ids, q_ref = [], pin.neutral(m)
    values: dict[str, float] = {}
    for i in range(1, m.njoints):
        jn, jm = m.names[i], m.joints[i]
        revolute = (
            jm.shortname().startswith("JointModelR") and jm.nq == 1 and not jm.shortname().startswith("JointModelRUB")
        )
        if jn in given or not revolute or jn in mimics:
            if jm.nq != 1:
                raise StructureError(
                    str(path), f"joint {jn} has {jm.nq} configuration coordinates; it cannot be locked at one value"
                )
            value = float(given.get(jn, 0.0))
            q_ref[jm.idx_q] = value
            lock_ids.append(i)
            values[jn] = value
            if jn not in given and jn in mimics:
                notes.append(f"joint {jn} mimics {mimics[jn]}; coupled joints are not modelled, so it is locked at 0")
            elif jn not in given:
                notes.append(f"joint {jn} ({jm.shortname()}) is not 1-DoF revolute; locked at {value:g}")
    reduced = pin.buildReducedModel(m, lock_ids, q_ref) if lock_ids else m
    joint_axes(reduced, str(path))
    rb = RigidBodyModel(reduced, str(path), notes)
    n = int(reduced.nv)
    if n < 1:
        raise StructureError(str(path), "no moving joint left")
    frame = _tool_frame(reduced, tool_frame)
    amap = angle_map or AngleMap.identity(n)
    if amap.n != n:
        raise OptionError("angle_map", f"{amap.n}x{amap.n}", f"must be {n}x{n} for {name}'s {n} joints")
    model = dynamics or UrdfDynamics(reduced, name)
    if model.n != n:
        raise OptionError("dynamics", model.name, f"has {model.n} coordinates; {name} has {n} joints")
    lo, hi = np.array(reduced.lowerPositionLimit), np.array(reduced.upperPositionLimit)
    lo[~(lo > -UNBOUNDED)], hi[~(hi < UNBOUNDED)] = -np.inf, np.inf  # no limits: said so, not +/- 1e16 rad
    v = np.array(reduced.velocityLimit)
    stem = path.stem
    if stem in HOME_POSES and len(HOME_POSES[stem]) == n:
        home = np.array(HOME_POSES[stem])
    else:
        finite = np.isfinite(lo) & np.isfinite(hi) & (np.abs(hi - lo) < 1e3)
        home = np.where(finite, 0.5 * (lo + hi), 0.0)
    return Robot(
        name=name if label is None else label,
        source=str(path),
        rigid_body=rb,
        joint_names=tuple(reduced.names[i] for i in range(1, reduced.njoints)),
        locked=values,
        tool_frame=frame,
        lower=lo,
        upper=hi,
        velocity_limit=v,
        angle_map=amap,
        dynamics=model,
        home=home,
        notes=tuple(notes),
    )
