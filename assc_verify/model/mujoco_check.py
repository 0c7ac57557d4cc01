"""A third, independent engine: MuJoCo's mass matrix and bias forces against Pinocchio's, from the same URDF.

MuJoCo (``pip install -e ".[mujoco]"``) has its own URDF importer and its own
recursive algorithms (CRB for M, RNE for the bias forces
qfrc_bias = C(q, dq) dq + G(q)); Pinocchio reads the URDF with urdfdom.  The
two agree to rounding when they read the same rigid bodies, so a
disagreement points at the file's reading, not at either engine.

How the URDF is handed to MuJoCo (its import defaults would otherwise add
or drop things the rigid-body model does not have):

* ``<visual>`` and ``<collision>`` are removed: meshes are not needed for the
  dynamics, and MuJoCo would otherwise compute inertias from geoms where a
  link has none (``inertiafromgeom``);
* ``<dynamics>`` is removed: MuJoCo turns ``damping`` and ``friction`` into
  joint damping and friction loss, which act outside qfrc_bias anyway but
  are left out so that both sides are the bare rigid body;
* ``<mimic>`` is removed and every joint the :class:`~assc_verify.robot.Robot`
  locks becomes a fixed joint at its locked value (the value folded into
  the joint's origin), as Pinocchio's ``buildReducedModel`` does;
* a ``<mujoco><compiler fusestatic="true" balanceinertia="false"
  discardvisual="true"/></mujoco>`` element: fixed-joint bodies are fused
  into their parents (Pinocchio merges them too) and inertias are taken as
  written, not "balanced" to satisfy the triangle inequality;
* gravity -9.81 m/s^2 along z in both, no armature (MuJoCo's default 0).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from assc_verify._check import integer
from assc_verify.errors import OptionError

if TYPE_CHECKING:
    from assc_verify.robot import Robot

Array = NDArray[np.float64]
RTOL = 1e-12
"""Agreement threshold, relative to each term's largest entry over the samples."""


def available() -> bool:
    """Whether the ``mujoco`` package can be imported."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def _floats(text: str | None, default: tuple[float, float, float]) -> Array:
    return np.array([float(x) for x in text.split()]) if text else np.array(default)


def mujoco_urdf_text(robot: Robot) -> str:
    """The robot's URDF prepared for MuJoCo's importer (see the module docstring)."""
    root = ET.parse(robot.source).getroot()
    for parent in root.iter():
        for child in list(parent):
            if child.tag in ("visual", "collision", "dynamics", "mimic", "transmission", "gazebo", "mujoco"):
                parent.remove(child)
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name not in robot.locked:
            continue
        value = float(robot.locked[name])
        kind = joint.get("type")
        axis_el = joint.find("axis")
        axis = _floats(axis_el.get("xyz") if axis_el is not None else None, (1.0, 0.0, 0.0))
        axis = axis / np.linalg.norm(axis)
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = _floats(origin.get("xyz"), (0.0, 0.0, 0.0))
        R = Rotation.from_euler("xyz", _floats(origin.get("rpy"), (0.0, 0.0, 0.0)))
        if kind in ("revolute", "continuous"):
            R = R * Rotation.from_rotvec(value * axis)
        elif kind == "prismatic":
            xyz = xyz + R.apply(value * axis)
        origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
        origin.set("rpy", " ".join(repr(float(x)) for x in R.as_euler("xyz")))
        joint.set("type", "fixed")
        for tag in ("axis", "limit", "safety_controller", "calibration"):
            for el in joint.findall(tag):
                joint.remove(el)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", {"fusestatic": "true", "balanceinertia": "false", "discardvisual": "true"})
    return ET.tostring(root, encoding="unicode")


@dataclass(frozen=True)
class MujocoCheck:
    """MuJoCo against Pinocchio at seeded random states.

    Attributes:
        robot: the robot's name.
        samples, seed: the states.
        max_rel: per term (``M``, ``bias`` = C dq + G, ``G``), the largest
            absolute difference over the samples divided by the term's largest entry.
        max_rel_model: the same for MuJoCo against the robot's own dynamics
            model mapped to joint angles (eq. (18) through T for the Scorbot;
            the CasADi recursion otherwise), friction left out.
        rtol: the threshold.
        agree: every term within rtol.
        joints: MuJoCo's joint names, in Pinocchio's order.
    """

    robot: str
    samples: int
    seed: int
    max_rel: dict[str, float]
    max_rel_model: dict[str, float]
    rtol: float
    agree: bool
    joints: list[str]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def mujoco_crosscheck(robot: Robot, *, samples: int = 200, seed: int = 0, rtol: float = RTOL) -> MujocoCheck:
    """M and qfrc_bias from MuJoCo against crba and rnea(q, dq, 0) from Pinocchio.

    Raises:
        OptionError: MuJoCo not installed (``pip install -e ".[mujoco]"``), bad samples/seed,
            or MuJoCo's model has other joints than the robot's.
        EngineRefusedError: MuJoCo's compiler refuses the model (a body's inertia it cannot represent).
    """
    integer("samples", samples, 1, 1_000_000)
    integer("seed", seed, 0)
    from assc_verify.model.crosscheck import sample_box

    try:
        import mujoco
    except ImportError:
        raise OptionError("engine", "mujoco", 'is not installed; pip install -e ".[mujoco]"') from None
    try:
        m = mujoco.MjModel.from_xml_string(mujoco_urdf_text(robot))
    except ValueError as exc:  # MuJoCo's compiler checks each body's inertia and says which body it refuses
        from assc_verify.errors import EngineRefusedError

        raise EngineRefusedError(
            "MuJoCo",
            robot.name,
            f"{' '.join(str(exc).split())} (MuJoCo compiles a body only with positive mass and positive principal "
            "inertias that satisfy the triangle inequality, or with neither; `assc-verify audit` names the links)",
        ) from None
    m.opt.gravity[:] = np.array(robot.rigid_body.model.gravity.linear)
    d = mujoco.MjData(m)
    names = [m.joint(i).name for i in range(m.njnt)]
    if m.nv != robot.n or sorted(names) != sorted(robot.joint_names):
        raise OptionError("robot", robot.name, f"MuJoCo reads joints {names}, the robot has {list(robot.joint_names)}")
    order = np.array([int(m.joint(j).dofadr[0]) for j in robot.joint_names])
    rng = np.random.default_rng(seed)
    lo, hi, v = sample_box(robot.rigid_body)
    q = rng.uniform(lo, hi, (samples, robot.n))
    dq = rng.uniform(-v, v, (samples, robot.n))
    rb = robot.rigid_body
    M_p, G_p = rb.mass_matrix(q), rb.gravity(q)
    bias_p = rb.rnea(q, dq, np.zeros_like(dq))
    M_m = np.empty_like(M_p)
    bias_m, G_m = np.empty_like(bias_p), np.empty_like(G_p)
    full = np.zeros((m.nv, m.nv))
    for k in range(samples):
        d.qpos[order] = q[k]
        d.qvel[:] = 0.0
        d.qvel[order] = dq[k]
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, full)
        M_m[k] = full[np.ix_(order, order)]
        bias_m[k] = d.qfrc_bias[order]
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        G_m[k] = d.qfrc_bias[order]

    def rel(a: Array, b: Array) -> float:
        return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))

    max_rel = {"M": rel(M_m, M_p), "bias": rel(bias_m, bias_p), "G": rel(G_m, G_p)}
    amap, model = robot.angle_map, robot.dynamics
    phi, dphi = amap.phi_from_q(q), amap.phi_from_q(dq)
    rows = [model.numpy_terms(phi[k], dphi[k]) for k in range(samples)]
    M_x = amap.matrix_q_from_phi(np.stack([r.M for r in rows]))
    G_x = amap.tau_q_from_phi(np.stack([r.G for r in rows]))
    bias_x = amap.tau_q_from_phi(np.stack([r.C @ dphi[k] + r.G for k, r in enumerate(rows)]))
    max_rel_model = {"M": rel(M_m, M_x), "bias": rel(bias_m, bias_x), "G": rel(G_m, G_x)}
    return MujocoCheck(
        robot=robot.name,
        samples=int(samples),
        seed=int(seed),
        max_rel=max_rel,
        max_rel_model=max_rel_model,
        rtol=float(rtol),
        agree=bool(all(x <= rtol for x in (*max_rel.values(), *max_rel_model.values()))),
        joints=list(robot.joint_names),
    )
