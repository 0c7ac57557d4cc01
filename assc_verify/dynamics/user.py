"""A user's own closed form, loaded from a Python file.

The file defines a function ``NAME(phi, dphi) -> (M, C, G)`` or
``(M, C, G, F)`` in NumPy, for one state: phi and dphi are (n,) arrays, M and
C (n, n), G and F (n,).  It may define ``ANGLE_MAP``, an n-by-n matrix with
phi = ANGLE_MAP q, q the URDF's joint angles (identity if absent).  The
module is imported from its own folder, so it may import files beside it.

Nothing of the user's code is trusted: a module that fails to import, a
missing function, a call that raises, or results of the wrong shape or with
NaN are :class:`~assc_verify.errors.UserModelError` (bad input).
"""

from __future__ import annotations

import importlib.util
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify._check import float_array
from assc_verify.dynamics import Array, Terms
from assc_verify.errors import ArgumentTypeError, AsscError, ComplexArrayError, UserModelError
from assc_verify.model.angle_map import AngleMap


def user_failure(spec: str, doing: str, exc: BaseException, role: str = "model") -> UserModelError:
    """What the user's code raising ``exc`` while ``doing`` something means: bad input naming the module.

    Every exception counts, ``SystemExit`` and ``KeyboardInterrupt`` included: user code must not choose the
    command's exit code (a ``sys.exit(0)`` at import would otherwise read as success to a script).  Only a real
    signal's ``KeyboardInterrupt`` (Ctrl-C, SIGTERM: :func:`assc_verify.interrupt.genuine`) is the user's wish to
    stop, and is raised again as itself.
    """
    from assc_verify.interrupt import genuine

    if genuine(exc):
        raise exc
    if isinstance(exc, SystemExit):
        what = f"called sys.exit({exc.code!r})"
    else:
        what = f"raised {type(exc).__name__}" + (f": {exc}" if str(exc) else "")
    return UserModelError(spec, f"{doing} {what}", role)


def _import(spec: str, path: Path) -> Any:
    """Execute the user's file with its folder first on sys.path.

    Python caches imported modules by name, so a helper ``parameters.py``
    beside one model would otherwise be reused for another model's
    ``parameters.py`` in another folder (or for an edited copy).  The names
    of the folder's own modules are therefore hidden from the cache while the
    file runs, and what it imported from its folder is dropped afterwards.
    """
    folder_path = path.parent.resolve()
    folder = str(folder_path)
    name = f"assc_verify_user_{path.stem}_{abs(hash(str(path.resolve())))}"
    module_spec = importlib.util.spec_from_file_location(name, path)
    if module_spec is None or module_spec.loader is None:
        raise UserModelError(spec, f"{path} is not a Python module")
    module = importlib.util.module_from_spec(module_spec)
    local = {p.stem for p in folder_path.glob("*.py")} | {
        p.name for p in folder_path.iterdir() if (p / "__init__.py").is_file()
    }
    hidden = {k: sys.modules.pop(k) for k in list(sys.modules) if k.split(".")[0] in local}
    sys.path.insert(0, folder)
    try:
        module_spec.loader.exec_module(module)
    except BaseException as exc:  # noqa: BLE001 - see user_failure
        raise user_failure(spec, f"importing {path.name}", exc) from exc
    finally:
        # the entry inserted above, wherever the module's own code moved it (it may insert paths itself)
        sys.path.remove(folder)
        for k in [k for k in sys.modules if k.split(".")[0] in local]:
            del sys.modules[k]
        sys.modules.update(hidden)
    return module


class UserModel:
    """A user's closed form behind the :class:`~assc_verify.dynamics.DynamicsModel` interface (NumPy only).

    Attributes:
        spec: ``MODULE.py:NAME`` as given.
        function: the user's function.
        angle_map: phi = T q (the module's ``ANGLE_MAP`` or the identity).
        n: number of coordinates.
        has_friction: the function returns F too.
    """

    parameter_names: tuple[str, ...] = ()

    def __init__(self, spec: str, function: Callable[..., Any], angle_map: AngleMap, n: int) -> None:
        self.spec = spec
        self.name = spec
        self.function = function
        self.angle_map = angle_map
        self.n = n
        self.nominal = np.zeros(0)
        self.structure = ("user", spec)  # NumPy only: no CasADi terms to compile
        out = self._call(np.zeros(n), np.zeros(n))
        self.has_friction = len(out) == 4

    def _call(self, phi: Array, dphi: Array) -> tuple[Array, ...]:
        n = self.n
        try:
            out = self.function(phi.copy(), dphi.copy())
        except BaseException as exc:  # noqa: BLE001 - see user_failure
            raise user_failure(self.spec, f"calling it at phi={phi.tolist()}", exc) from exc
        if not isinstance(out, (tuple, list)) or len(out) not in (3, 4):
            raise UserModelError(self.spec, f"must return (M, C, G) or (M, C, G, F), got {type(out).__name__}")
        shapes = ((n, n), (n, n), (n,), (n,))
        arrays = []
        for label, value, shape in zip("MCGF", out, shapes, strict=False):
            try:
                a = float_array(label, value)  # may run the user's own __array__
            except ComplexArrayError:
                raise UserModelError(self.spec, f"{label} is complex at phi={phi.tolist()}; it must be real") from None
            except ArgumentTypeError:
                raise UserModelError(self.spec, f"{label} is not numeric") from None
            except BaseException as exc:  # noqa: BLE001 - see user_failure
                raise user_failure(self.spec, f"converting its {label}", exc) from exc
            if a.shape != shape:
                raise UserModelError(self.spec, f"{label} has shape {a.shape}, expected {shape} for {n} joints")
            if not np.all(np.isfinite(a)):
                raise UserModelError(self.spec, f"{label} is not finite at phi={phi.tolist()}, dphi={dphi.tolist()}")
            arrays.append(a)
        return tuple(arrays)

    def numpy_terms(self, x: Array, dx: Array, theta: Array | None = None) -> Terms:
        out = self._call(float_array("phi", x), float_array("dphi", dx))
        F = out[3] if len(out) == 4 else np.zeros(self.n)
        return Terms(out[0], out[1], out[2], F)

    def batch_terms(self, phi: Array, dphi: Array, theta: Array | None = None) -> Terms:
        """The terms at N states: (N, n, n), (N, n, n), (N, n), (N, n) (a closed form has no theta)."""
        rows = [self.numpy_terms(phi[k], dphi[k]) for k in range(phi.shape[0])]
        return Terms(*(np.stack([r[i] for r in rows]) for i in range(4)))

    def casadi_terms(self, x: Any, dx: Any, theta: Any) -> Terms:
        raise UserModelError(self.spec, "a NumPy closed form has no CasADi backend")

    def loaded(self, theta: Array, factor: float) -> Array:
        raise UserModelError(self.spec, "a closed form without a parameter vector cannot be rescaled")


def load_user_attribute(spec: str, kind: str, accepts: Callable[[Any], bool]) -> tuple[Any, Any]:
    """The module of ``MODULE.py:NAME`` (imported from its own folder) and its attribute NAME.

    Args:
        spec: path of a Python file, a colon, a name.
        kind: what NAME must be, for the messages ("function", "Part").
        accepts: whether an attribute is one.

    Raises:
        UserModelError: bad spec, no such file, a module that does not import, no such attribute or not one.
    """
    role = "model" if kind == "function" else kind.lower()
    if not isinstance(spec, str) or ":" not in spec:
        raise UserModelError(str(spec), f"expected MODULE.py:NAME (a Python file, a colon, a {kind} name)", role)
    file, _, name = spec.rpartition(":")
    path = Path(os.path.expanduser(file))
    if not file or not name.isidentifier():
        raise UserModelError(spec, f"expected MODULE.py:NAME (a Python file, a colon, a {kind} name)", role)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "is not a regular file" if path.exists() else "does not exist"
        raise UserModelError(spec, f"{file} {what}; expected a Python file", role)
    try:
        module = _import(spec, path)
    except UserModelError as exc:
        raise UserModelError(spec, exc.reason, role) from exc.__cause__
    value = getattr(module, name, None)
    if value is None or not accepts(value):
        found = sorted(k for k, v in vars(module).items() if accepts(v) and not k.startswith("_"))
        kinds = "functions" if kind == "function" else f"{kind}s"
        reason = f"{path.name} defines no {kind} {name} ({kinds} there: {', '.join(found) or 'none'})"
        raise UserModelError(spec, reason, role)
    return module, value


def load_user_model(spec: str, n: int | None = None) -> UserModel:
    """Load ``MODULE.py:NAME``.

    Args:
        spec: path of a Python file, a colon, the function's name.
        n: number of joints expected (the URDF's); None takes it from ``ANGLE_MAP`` or fails.

    Raises:
        UserModelError: bad spec, a module that does not import, no such
            function, an ``ANGLE_MAP`` that is not an invertible n-by-n matrix,
            or a function whose results have the wrong shapes.
    """
    if n is not None:
        from assc_verify._check import integer

        n = integer("n", n, 1, 1000, "joints of a closed form")
    module, function = load_user_attribute(spec, "function", callable)
    T = getattr(module, "ANGLE_MAP", None)
    amap = None
    if T is not None:
        try:
            amap = AngleMap(T)
        except AsscError as exc:  # a malformed ANGLE_MAP is bad input
            reason = f"ANGLE_MAP is not an invertible square matrix of real numbers ({exc})"
            raise UserModelError(spec, reason) from None
        except BaseException as exc:  # noqa: BLE001 - see user_failure (its __array__ is the user's code)
            raise user_failure(spec, "reading its ANGLE_MAP", exc) from exc
        if n is not None and amap.n != n:
            raise UserModelError(spec, f"ANGLE_MAP is {amap.n}x{amap.n}; the URDF has {n} joints")
        n = amap.n
    if n is None:
        raise UserModelError(spec, "the number of joints is unknown: give a URDF or define ANGLE_MAP")
    return UserModel(spec, function, amap if amap is not None else AngleMap.identity(n), n)
