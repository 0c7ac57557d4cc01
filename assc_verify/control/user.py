"""Your own controller: a law in a Python file, loaded by ``FILE.py:NAME`` and registered beside the built-in ones.

A user's law is one of

* a :class:`~assc_verify.control.laws.Controller` subclass (the built-in laws' own interface: a ``name``, a
  frozen ``gains`` dataclass, ``weights_per_joint`` for an adaptive law, and
  ``law(ops, g, phi, dphi, ref, W, p_nominal) -> LawOutput``), instantiated with its defaults; or an instance
  of one;
* a function ``law(ops, phi, dphi, ref, model) -> tau`` for a fixed law without gains of its own: ``ref`` is
  (phi_d, dphi_d, ddphi_d) and ``model(phi, dphi)`` gives the nominal (M, C, G, F).

Written with the backend ``ops`` (:mod:`assc_verify.control.ops`: ``ops.sin``, ``ops.mv``, ``ops.sign``, ...)
it runs in both: NumPy on the reference engine, CasADi in the compiled engine (and where exact derivatives
are needed).  Written with NumPy itself it runs on the reference engine only; :func:`casadi_problem` says why,
and :func:`assc_verify.simulation.run.plan` then takes the reference engine, or refuses the compiled one by
name.

:func:`load_controller` imports the module from its own folder (as ``--model`` does), checks the law once at
the robot's home state with NumPy (the command's shape and finiteness, the weight rate's shape) and registers
its class (:func:`~assc_verify.control.laws.register_controller`), so that it is known by name in this process
as the built-in laws are.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from assc_verify.control.laws import CONTROLLERS, Controller, LawOutput, register_controller
from assc_verify.errors import UserModelError

if TYPE_CHECKING:
    from assc_verify.robot import Robot


@dataclass(frozen=True)
class NoGains:
    """The gain bundle of a law that has none (a function law)."""


@dataclass(frozen=True)
class FunctionLaw(Controller):
    """A fixed law given as a function ``law(ops, phi, dphi, ref, model) -> tau`` (module docstring)."""

    name: ClassVar[str] = "function"
    description: ClassVar[str] = "a user's law, given as a function"
    function: ClassVar[Callable[..., Any] | None] = None
    gains: NoGains = field(default_factory=NoGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):  # type: ignore[no-untyped-def]
        def model(ph: Any, dph: Any) -> tuple[Any, Any, Any, Any]:
            return ops.model(ph, dph, p_nominal)

        fn = type(self).function
        assert fn is not None
        return LawOutput(fn(ops, phi, dphi, ref, model), W, {})


def _is_law_function(value: Any) -> bool:
    if not inspect.isfunction(value):
        return False
    try:
        params = list(inspect.signature(value).parameters)
    except (TypeError, ValueError):
        return False
    return len(params) == 5


def _accepts(value: Any) -> bool:
    return (
        (isinstance(value, type) and issubclass(value, Controller) and value is not Controller)
        or isinstance(value, Controller)
        or _is_law_function(value)
    )


def _instance(spec: str, value: Any) -> Controller:
    if isinstance(value, Controller):
        return value
    if isinstance(value, type):
        try:
            return value()
        except Exception as exc:  # a user's constructor: any failure is theirs, said in one line
            raise UserModelError(spec, f"{value.__name__}() failed: {type(exc).__name__}: {exc}", "controller") from exc
    cls: Any = type(value.__name__, (FunctionLaw,), {"name": value.__name__, "function": staticmethod(value)})
    cls.__module__ = value.__module__
    law: Controller = dataclass(frozen=True)(cls)()
    return law


def check_law(controller: Controller, robot: Any, spec: str = "") -> None:
    """Run the law once with NumPy at the robot's home state, at rest on a reference 0.01 rad away, and refuse
    what no engine could run: an exception, a command that is not n finite numbers, a weight rate of the wrong
    size.

    Raises:
        UserModelError: the law fails, naming the spec (or the law's name) and the problem.
    """
    from assc_verify.control.ops import NUMPY
    from assc_verify.dynamics.user import user_failure

    who = spec or controller.name
    n = robot.n
    phi = np.zeros(n)
    # its inputs read-only: a law that writes into the reference or the state would change what the engine
    # does next (the arrays are the engine's own), so it is refused here, at the first write
    ref = (_read_only(np.full(n, 0.01)), _read_only(np.zeros(n)), _read_only(np.zeros(n)))
    W = _read_only(controller.initial_weights(n))
    ops = NUMPY.with_model(robot.dynamics)
    try:
        g = controller.gain_values(controller.gain_vector())
        out = controller.law(
            ops, g, _read_only(phi), _read_only(np.zeros(n)), ref, W, _read_only(robot.dynamics.nominal)
        )
    except BaseException as exc:  # noqa: BLE001 - the user's law: whatever it raises is theirs (see user_failure)
        raise user_failure(who, "the law", exc, "controller") from exc
    if not isinstance(out, tuple) or len(out) != 3:
        raise UserModelError(who, "law must return LawOutput(command, weight_rate, signals)", "controller")
    kind = command_problem(out[0])
    if kind is not None:
        raise UserModelError(who, f"the command must be {n} real torques; got {kind}", "controller")
    tau = np.asarray(out[0], dtype=float) if _numeric(out[0]) else None
    if tau is None or tau.shape not in ((n,), (n, 1)):
        shape = "not numbers" if tau is None else f"shape {tau.shape}"
        raise UserModelError(who, f"the command must be {n} torques (one per joint); got {shape}", "controller")
    if not np.all(np.isfinite(tau)):
        raise UserModelError(who, f"the command at the home state is not finite: {tau.ravel().tolist()}", "controller")
    dW = np.atleast_1d(np.asarray(out[1], dtype=float)) if _numeric(out[1]) else None
    if dW is None or dW.size != controller.weight_count(n):
        raise UserModelError(
            who, f"the weight rate must have {controller.weight_count(n)} entries (weights_per_joint x n)", "controller"
        )


def _read_only(x: Any) -> np.ndarray:
    a = np.array(x, dtype=float)
    a.flags.writeable = False
    return a


def users_law(controller: Controller) -> bool:
    """Whether the law is a user's (not one of the library's own, which are written with ops and built by its
    engines)."""
    return not type(controller).__module__.startswith("assc_verify.")


def command_problem(x: Any) -> str | None:
    """What is wrong with a command that converts to floats only by accident: strings (numeric text) or
    complex numbers (NumPy would drop the imaginary part with a warning); None for real numbers (at once for an
    array of them, as the reference engine's every step has)."""
    try:
        if np.asarray(x).dtype.kind in "biuf":
            return None
    except Exception:  # noqa: BLE001, S110 - not one array: each entry is looked at below
        pass
    try:
        kinds = {np.asarray(v).dtype.kind for v in np.ravel(np.asarray(x, dtype=object))}
    except Exception:  # noqa: BLE001 - not array-like: the shape check says so
        return None
    if kinds & {"U", "S"}:
        return "text, not numbers"
    if "c" in kinds:
        return "complex numbers"
    return None


def _numeric(x: Any) -> bool:
    try:
        np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


_CASADI: dict[tuple[type, int, tuple[Any, ...]], str | None] = {}


def casadi_problem(controller: Controller, robot: Any) -> str | None:
    """Why the law cannot be built on CasADi symbols (the compiled engine's backend), or None if it can: the law
    is traced once on symbols of the robot's size (cached per law class and robot).  A NumPy function applied to
    a symbol counts as a failure (CasADi still accepts some with a deprecation notice, which is made an error
    here): such a law is written with NumPy, not with ``ops``."""
    if not users_law(controller):
        return None  # the library's own laws are written with ops, and its engines build them
    key = (type(controller), robot.n, tuple(robot.dynamics.structure))  # the model's whole structure: its terms
    if key not in _CASADI:
        with warnings.catch_warnings():
            warnings.simplefilter("error", FutureWarning)
            _CASADI[key] = _trace(controller, robot)
    return _CASADI[key]


def _trace(controller: Controller, robot: Any) -> str | None:
    import casadi as ca

    from assc_verify.control.ops import CASADI

    n = robot.n
    try:
        x = ca.SX.sym("x", 2 * n)
        ref = (ca.SX.sym("r", n), ca.SX.sym("dr", n), ca.SX.sym("ddr", n))
        W = ca.SX.sym("W", controller.weight_count(n))
        g = controller.gain_values(ca.SX.sym("g", controller.gain_vector().size))
        p = ca.DM(np.asarray(robot.dynamics.nominal, dtype=float))
        tau = controller.law(CASADI.with_model(robot.dynamics), g, x[:n], x[n:], ref, W, p)[0]
        if not isinstance(tau, (ca.SX, ca.DM)) or tau.numel() != n:
            raise TypeError(f"the command is {type(tau).__name__}, not {n} CasADi expressions")
    except FutureWarning:
        return "a NumPy function was applied to a CasADi symbol; write the law with ops"
    except Exception as exc:  # the user's law on symbols: whatever it raises is the reason
        text = str(exc).strip()
        return f"{type(exc).__name__}: {text.splitlines()[0] if text else 'no message'}"
    return None


def load_controller(spec: str, robot: Robot) -> Controller:
    """The law of ``FILE.py:NAME`` (module docstring), checked on ``robot``, the robot it will run on (its home
    state, its n joints), and registered under its name.

    Raises:
        UserModelError: the file does not import, has no such name, the name is no law, the law fails its check,
            or its name is a built-in law's.
        ArgumentTypeError: ``robot`` is not a :class:`~assc_verify.robot.Robot`.
    """
    from assc_verify._check import require_type
    from assc_verify.dynamics.user import load_user_attribute
    from assc_verify.robot import Robot

    require_type("robot", robot, Robot, "a Robot: the robot the law will run on")
    _, value = load_user_attribute(spec, "controller", _accepts)
    ctrl = _instance(spec, value)
    if not isinstance(ctrl.name, str) or not ctrl.name.isidentifier():
        raise UserModelError(spec, f"its name must be an identifier; got {ctrl.name!r}", "controller")
    known = CONTROLLERS.get(ctrl.name)
    if known is not None and known.__module__.startswith("assc_verify."):
        raise UserModelError(
            spec, f"its name {ctrl.name!r} is a built-in law's; give it a name of its own", "controller"
        )
    check_law(ctrl, robot, spec)
    register_controller(type(ctrl), replace=True)
    return ctrl
