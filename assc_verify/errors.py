"""Exceptions raised by assc_verify.

Every exception derives from :class:`AsscError` and from the builtin it
refines, carries the offending data as attributes, and builds its own
message.  The command-line interface turns any :class:`AsscError` into one
line on stderr and exit code 2 (bad input).
"""

from __future__ import annotations

from typing import Any

SHOWN_CHARS = 200
"""Longest rendering of a user's value in a message [characters]; longer ones are cut in the middle."""


def shown(value: Any, quote: bool = True) -> str:
    """``repr(value)`` (or ``str`` with ``quote=False``) cut to :data:`SHOWN_CHARS`, so that a 100,000-character
    argument does not come back whole in the one line of an error."""
    text = repr(value) if quote else str(value)
    if len(text) <= SHOWN_CHARS:
        return text
    half = (SHOWN_CHARS - 5) // 2
    return f"{text[:half]}...{text[-half:]} ({len(text):,} characters)"


class AsscError(Exception):
    """Base class of every error raised by assc_verify.

    Every subclass pickles with the arguments it was raised with (the builtin ``Exception`` pickles only
    the message, which the subclasses' constructors do not take): an error raised in a worker process
    reaches the caller as itself instead of breaking the pool.
    """

    def __new__(cls, *args: Any, **kwargs: Any) -> AsscError:
        self = super().__new__(cls, *args)
        self._raised_with = (args, kwargs)
        return self

    _raised_with: tuple[tuple[Any, ...], dict[str, Any]]

    def __reduce__(self) -> tuple[Any, ...]:
        args, kwargs = getattr(self, "_raised_with", (self.args, {}))
        state = {k: v for k, v in self.__dict__.items() if k != "_raised_with"}
        return (_rebuild, (type(self), args, kwargs, state))


def _rebuild(cls: type[AsscError], args: tuple[Any, ...], kwargs: dict[str, Any], state: dict[str, Any]) -> AsscError:
    """An :class:`AsscError` raised again from its constructor's arguments, with its attributes as they were."""
    err = cls(*args, **kwargs)
    err.__dict__.update(state)
    return err


class ParameterError(AsscError, ValueError):
    """A parameter has a value the model cannot use.

    Attributes:
        name: the parameter's name, e.g. ``"kappa3"``.
        value: the offending value.
        reason: why the value is rejected.
    """

    def __init__(self, name: str, value: Any, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f"parameter {name}={shown(value)}: {reason}")


class InfeasibleError(ParameterError):
    """The parameters admit no physical rigid bodies (a negative mass or second moment): a finding about the
    values, which a sweep judges and counts at that point rather than stopping."""


class UrdfError(AsscError, ValueError):
    """A URDF file cannot be read or parsed.

    Attributes:
        path: the file that was given.
        reason: what went wrong (parser message where there is one).
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"URDF {shown(path, quote=False)}: {reason}")


class StructureError(UrdfError):
    """A URDF parses but its joints do not have the paper's structure.

    The paper's model (eq. 18) is for a fixed-base serial chain of three
    revolute joints (base yaw, shoulder pitch, elbow pitch).
    """


class ShapeError(AsscError, ValueError):
    """An array argument has the wrong shape.

    Attributes:
        name: argument name.
        shape: the shape that was given.
        expected: a description of the accepted shapes.
    """

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = shape
        self.expected = expected
        super().__init__(f"{name} has shape {shape}, expected {expected}")


class OptionError(AsscError, ValueError):
    """A user option (sample count, seed, output directory...) is invalid.

    Attributes:
        option: the parameter's name as the library spells it (``"samples"``, ``"log_interval"``);
            the command line renames it to its own spelling (``--samples``) with :meth:`renamed`.
        value: the offending value.
        reason: why it is rejected.
    """

    def __init__(self, option: str, value: Any, reason: str) -> None:
        self.option = option
        self.value = value
        self.reason = reason
        super().__init__(f"{option}={shown(value)}: {reason}")

    def renamed(self, option: str) -> OptionError:
        """The same error (same class, value and reason) under another name for the option."""
        err = OptionError.__new__(type(self))
        assert isinstance(err, OptionError)  # __new__ of an OptionError subclass
        OptionError.__init__(err, option, self.value, self.reason)
        return err


class ResourceError(OptionError):
    """An option asks for more memory or time than a run may take; the message says the limit and why."""


class ArgumentTypeError(AsscError, TypeError):
    """A library function was given an argument of the wrong type.

    Attributes:
        name: the argument's name.
        value: what was given.
        expected: a description of the accepted types.
    """

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name}={shown(value)} ({type(value).__name__}): expected {expected}")


class ComplexArrayError(ArgumentTypeError):
    """An array argument holds complex numbers where the library computes with real ones (NumPy's cast would
    drop the imaginary part with a warning only)."""

    def __init__(self, name: str, value: Any) -> None:
        super().__init__(name, value, "real numbers (complex values are refused)")


class KinematicsError(AsscError, ValueError):
    """A Cartesian point or path the inverse kinematics cannot follow.

    Attributes:
        t: time of the offending sample [s] (None for a single point).
        point: the Cartesian point, (3,) [m].
        reason: why.
    """

    def __init__(self, t: float | None, point: Any, reason: str) -> None:
        self.t = t
        self.point = [float(x) for x in point]
        self.reason = reason
        where = "" if t is None else f" at t={t:.6g} s"
        pt = "(" + ", ".join(f"{x:.6g}" for x in self.point) + ") m"
        super().__init__(f"point {pt}{where}: {reason}")


class UnreachableError(KinematicsError):
    """The point is outside the arm's reach (or the IK found no solution on the branch)."""


class SingularityError(KinematicsError):
    """The path comes within the singularity threshold of a kinematic singularity."""


class JointLimitError(KinematicsError):
    """The solution on the chosen branch leaves the joint limits."""


class UserModelError(AsscError, ValueError):
    """A user's code (a closed-form model, a part of claims) cannot be used: the module does not import, the
    name is missing, or it returns the wrong shapes.

    Attributes:
        spec: what was given (``MODULE.py:NAME``).
        reason: what went wrong.
        what: what the code was to be ("model", "part").
    """

    def __init__(self, spec: str, reason: str, what: str = "model") -> None:
        self.spec = spec
        self.reason = reason
        self.what = what
        super().__init__(f"{what} {shown(spec, quote=False)}: {reason}")


class EngineRefusedError(AsscError, ValueError):
    """An independent engine (MuJoCo) refuses a model the library itself accepts.

    Attributes:
        engine: the engine's name.
        robot: the robot's name.
        reason: the engine's own message and what it requires.
    """

    def __init__(self, engine: str, robot: str, reason: str) -> None:
        self.engine = engine
        self.robot = robot
        self.reason = reason
        super().__init__(f"{engine} refuses {shown(robot, quote=False)}: {reason}")


class Terminated(KeyboardInterrupt):
    """The process was asked to stop (SIGTERM).

    It is an interrupt, so everything that cleans up after Ctrl-C (worker pools stopped, staging folders
    removed, a solver asked to return) does the same for it; the command line exits with 143 (128 + 15).
    """
