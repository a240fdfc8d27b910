"""Your own controller in the scorecard: ``puma-eval --controllers osc my_ctrl:MyController``.

A controller name with a colon is ``MODULE:ATTR`` (the module importable from the current folder or
``PYTHONPATH``) or ``path/to/file.py:ATTR``. ``ATTR`` is a class or a factory, called with no
arguments once per batch; what it returns follows the controller protocol
(``controllers.TorqueController``), over a batch of N envs:

    ctrl.reset(trajectories, env_ids=None)  # at the start: the N envs' task-space paths
    tau = ctrl(t, q, dq)                    # t (N,) [s], q (N, 3) [rad], dq (N, 3) [rad/s] -> (N, 3) [Nm]
    ctrl.fallback                           # optional, from construction on: bool (N,), counted as solver_fallbacks

A call that also takes the keywords ``tip_pose`` and ``tip_velocity`` (each (N, 3) or None) gets
the tip a tracker measures on a scenario with one (``pumasim_tracker``); elsewhere it is called
with t, q, dq alone.

Each trajectory has ``duration`` [s], ``space`` ("task") and ``sample(t) -> (x, dx, ddx)``, each
(3,) for a float t or (len(t), 3) for an array: the pose (x, y, alpha) [m, m, rad] and its
derivatives. The env clips the torques to the limits (156.4, 89.4, 20.1 Nm). The controller is
scored on every scenario of the run, beside the built-in ones, its row named ``MODULE:ATTR`` (a
file's ``file:ATTR``). ``docs/examples/my_controller.py`` is one.

An object that breaks the protocol (no ``reset``, a ``reset`` or call that cannot take the
protocol's arguments or raises, a torque array of the wrong shape or not finite) ends the run with
one line naming the controller and what was wrong (an exception: its type, its message and the
innermost line of the user's code it came from).
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
import sys
import sysconfig
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import controllers
import puma_env
import train
from puma_env.sensing import takes_tip
from puma_env.validation import check_real_array
from train.evaluation.specs import ControllerSpec, UsageError

PROTOCOL = "reset(trajectories, env_ids=None) and __call__(t, q, dq) -> (N, 3) torques [Nm]"


def is_user_controller(name: str) -> bool:
    """A ``MODULE:ATTR`` or ``path/file.py:ATTR`` name (the built-in names have no colon)."""
    return ":" in name


def _names_a_file(where: str) -> bool:
    """``path/to/file.py`` (or any path), not ``MODULE``: the part before ``:ATTR``."""
    return where.endswith(".py") or os.sep in where or "/" in where


def _import_module(where: str, name: str) -> Any:
    if _names_a_file(where):
        path = Path(where).expanduser()
        if path.is_dir():
            raise UsageError(f"controller {name}: {where} is a folder; name a Python file in it, {where}/FILE.py:ATTR")
        if not path.is_file():
            raise UsageError(f"controller {name}: no such file {where}")
        module_name = f"puma_eval_user_{abs(hash(str(path.resolve())))}"
        spec = importlib.util.spec_from_file_location(module_name, path)
        if spec is None or spec.loader is None:
            raise UsageError(f"controller {name}: cannot load {where} as a Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as error:
            sys.modules.pop(module_name, None)
            raise UsageError(f"controller {name}: importing {where} raised {_what(error)}") from None
        return module
    cwd = os.getcwd()
    if cwd not in sys.path:  # 'importable from the current folder', as `python -m` would do
        sys.path.insert(0, cwd)
    try:
        return importlib.import_module(where)
    except ModuleNotFoundError as error:
        if error.name is not None and where.startswith(error.name):
            raise UsageError(f"controller {name}: no module {where!r} in the current folder or on PYTHONPATH") from None
        raise UsageError(f"controller {name}: importing {where} raised ModuleNotFoundError: {error}") from None
    except Exception as error:
        raise UsageError(f"controller {name}: importing {where} raised {_what(error)}") from None


def _shadowed(module: Any, where: str) -> str:
    """Where an installed module of that name hides the user's file of the current folder (a
    ``controllers.py`` beside the package ``controllers``): the hint to name the file instead."""
    own = Path.cwd() / (where.replace(".", os.sep) + ".py")
    loaded = getattr(module, "__file__", None)
    if where.endswith(".py") or not own.is_file() or loaded is None or Path(loaded).resolve() == own.resolve():
        return ""
    return f" (the {where} imported is {loaded}, not ./{own.name}: name the file, ./{own.name}:ATTR)"


def load_factory(name: str) -> Callable[[], Any]:
    """The class or factory that ``MODULE:ATTR`` / ``file.py:ATTR`` names."""
    where, _, attr = name.rpartition(":")
    if not where or not attr.isidentifier():
        raise UsageError(f"controller {name}: expected MODULE:ATTR or path/to/file.py:ATTR")
    module = _import_module(where, name)
    factory = getattr(module, attr, None)
    if factory is None:
        raise UsageError(f"controller {name}: {where} has no attribute {attr!r}{_shadowed(module, where)}")
    if not callable(factory):
        raise UsageError(f"controller {name}: {attr} is not a class or factory (type {type(factory).__name__})")
    return factory


class CheckedController:
    """A user's controller behind the protocol's checks: each broken rule is one ``UsageError``."""

    def __init__(self, name: str, controller: Any) -> None:
        self.name = name
        self.controller = controller
        for method, arguments in (("reset", "trajectories, env_ids"), ("__call__", "t, q, dq")):
            if not callable(getattr(controller, method, None)):
                kind = type(controller).__name__
                raise UsageError(f"controller {name}: a {kind} has no {method}(); the protocol is {PROTOCOL}")
            if (signature := _signature(getattr(controller, method))) is not None:
                try:
                    signature.bind(*arguments.split(", "))
                except TypeError:
                    message = f"its {method}{signature} cannot be called as {method}({arguments})"
                    raise UsageError(f"controller {name}: {message}; the protocol is {PROTOCOL}") from None
        if hasattr(controller, "fallback"):  # optional: where the last call's torque was a fallback
            self.fallback = np.zeros(0, dtype=bool)

    def reset(self, trajectories: Sequence[Any], env_ids: Any = None) -> None:
        try:
            self.controller.reset(trajectories, env_ids)
        except Exception as error:
            raise UsageError(f"controller {self.name}: reset(trajectories, env_ids) raised {_what(error)}") from None

    def __call__(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        try:
            tau = self.controller(t, q, dq)
        except Exception as error:
            raise UsageError(f"controller {self.name}: calling it with t, q, dq raised {_what(error)}") from None
        return self._checked(tau, t, q)

    def _checked(self, tau: Any, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``tau`` as an (N, 3) array of finite torques (and the ``fallback`` flags, when the
        controller has them, as (N,) bools), or one UsageError naming what is wrong."""
        if tau is None:
            raise UsageError(f"controller {self.name}: returned None, not torques")
        try:
            tau = check_real_array("torques", tau)  # a cast would drop a complex torque's imaginary part
        except ValueError:
            kind = (
                f"{type(tau).__name__} of {np.asarray(tau).dtype}"
                if isinstance(tau, np.ndarray)
                else type(tau).__name__
            )
            raise UsageError(f"controller {self.name}: returned a {kind}, not an array of torques") from None
        expected = q.shape
        if tau.shape != expected:
            raise UsageError(f"controller {self.name}: returned torques of shape {tau.shape}, expected {expected} [Nm]")
        if not np.isfinite(tau).all():
            row = int(np.argmin(np.isfinite(tau).all(axis=-1))) if tau.ndim == 2 else 0
            state = f"at t = {float(np.reshape(t, -1)[row]):g} s, q = {np.round(q[row], 4).tolist()} rad"
            where = f"env {row} of its batch of {len(q)}"
            raise UsageError(
                f"controller {self.name}: returned non-finite torques {tau[row].tolist()} {state} ({where})"
            )
        if hasattr(self, "fallback"):
            fallback = np.asarray(getattr(self.controller, "fallback", False), dtype=bool)
            if fallback.shape != expected[:1]:
                shapes = f"fallback of shape {fallback.shape}, expected {expected[:1]} (bool)"
                raise UsageError(f"controller {self.name}: {shapes}")
            self.fallback = fallback
        return tau


class CheckedTipController(CheckedController):
    """A checked controller whose call takes the protocol's optional tracker keywords
    (``takes_tip``): on a scenario with a tracker it gets the measured tip pose and velocity."""

    def __call__(  # type: ignore[override]
        self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, tip_pose: Any = None, tip_velocity: Any = None
    ) -> np.ndarray:
        if tip_pose is None and tip_velocity is None:
            return super().__call__(t, q, dq)
        try:
            tau = self.controller(t, q, dq, tip_pose=tip_pose, tip_velocity=tip_velocity)
        except Exception as error:
            message = f"calling it with t, q, dq, tip_pose, tip_velocity raised {_what(error)}"
            raise UsageError(f"controller {self.name}: {message}") from None
        return self._checked(tau, t, q)


def checked(name: str, controller: Any) -> CheckedController:
    """``controller`` behind the protocol's checks, handed the tracker's tip when its call takes it."""
    return (CheckedTipController if takes_tip(controller) else CheckedController)(name, controller)


def _signature(method: Callable[..., Any]) -> inspect.Signature | None:
    """The method's signature, None where Python cannot tell it (a builtin's)."""
    try:
        return inspect.signature(method)
    except (TypeError, ValueError):
        return None


# Where code that is not the user's lies: the standard library, the installed packages, this project's.
_LIBRARY = tuple(
    os.path.join(folder, "")
    for folder in {
        *(sysconfig.get_paths()[key] for key in ("stdlib", "platstdlib", "purelib", "platlib")),
        *(str(Path(package.__file__).resolve().parent) for package in (controllers, puma_env, train)),
    }
)


def _user_line(error: Exception) -> str:
    """`` (at FILE:LINE, in FUNCTION)``: the innermost frame of the user's code in the error's
    traceback (when every frame is a library's, the first after this module's call into it), FILE
    relative to the current folder when it lies in it; empty without a frame."""
    frames = [f for f in traceback.extract_tb(error.__traceback__)[1:] if not f.filename.startswith("<")]
    own = [f for f in frames if not os.path.abspath(f.filename).startswith(_LIBRARY)]
    frame = own[-1] if own else frames[0] if frames else None
    if frame is None:
        return ""
    path = os.path.abspath(frame.filename)
    shown = os.path.relpath(path) if path.startswith(os.path.join(os.getcwd(), "")) else path
    return f" (at {shown}:{frame.lineno}, in {frame.name})"


def _what(error: Exception) -> str:
    """The error's type and message on one line, and where in the user's code it came from."""
    return f"{type(error).__name__}: {' '.join(str(error).split())}{_user_line(error)}"


def row_name(name: str) -> str:
    """The scorecard's name of a user's controller: ``MODULE:ATTR`` as given, a file's
    ``path/to/file.py:ATTR`` as ``file:ATTR``."""
    where, _, attr = name.rpartition(":")
    if _names_a_file(where):
        return f"{Path(where).stem}:{attr}"
    return name


def user_spec(name: str) -> ControllerSpec:
    """The spec of ``MODULE:ATTR`` / ``file.py:ATTR`` (named by ``row_name``); builds one
    controller now so that a broken one is refused before anything runs."""
    factory = load_factory(name)

    def build() -> CheckedController:
        try:
            controller = factory()
        except Exception as error:
            raise UsageError(f"controller {name}: calling {name.rpartition(':')[2]}() raised {_what(error)}") from None
        return checked(name, controller)

    build()
    return ControllerSpec(row_name(name), "user", factory=build)
