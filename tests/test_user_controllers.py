"""The checks on a user's controller (``train.evaluation.user_controllers``), called directly: the
torques it returns and the module its name gives, each broken rule one line naming what is wrong."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from train.evaluation.specs import UsageError
from train.evaluation.user_controllers import checked, load_factory


class Returns:
    """A controller that returns ``tau`` whatever it is given."""

    def __init__(self, tau):
        self.tau = tau

    def reset(self, trajectories, env_ids=None):
        pass

    def __call__(self, t, q, dq):
        return self.tau


@pytest.mark.parametrize(
    ("tau", "n", "problem"),
    [
        ([1.0, 2.0, 3.0], 2, "returned torques of shape (3,), expected (2, 3) [Nm]"),
        (
            [[1.0, 2.0, 3.0], [np.nan, 0.0, 0.0]],
            2,
            "returned non-finite torques [nan, 0.0, 0.0] at t = 1.5 s, q = [0.1, 0.2, 0.3] rad "
            "(env 1 of its batch of 2)",
        ),
        (
            [[1.0, 2.0, np.nan]],
            1,
            "returned non-finite torques [1.0, 2.0, nan] at t = 1.5 s, q = [0.1, 0.2, 0.3] rad "
            "(env 0 of its batch of 1)",
        ),
        (np.full((1, 3), 5.0 + 1j), 1, "returned a ndarray of complex128, not an array of torques"),
        (np.full((1, 3), "5.0"), 1, "returned a ndarray of <U3, not an array of torques"),
        ({"tau": 1.0}, 1, "returned a dict, not an array of torques"),
    ],
    ids=["one-row-for-two-envs", "nan-in-env-1-only", "nan-in-one-joint", "complex", "strings", "a-dict"],
)
def test_torques_that_break_the_protocol_are_one_line_naming_what_and_where(tau, n, problem):
    ctrl = checked("my_ctrl:C", Returns(tau))
    with pytest.raises(UsageError) as raised:
        ctrl(np.full(n, 1.5), np.tile([0.1, 0.2, 0.3], (n, 1)), np.zeros((n, 3)))
    assert str(raised.value) == f"controller my_ctrl:C: {problem}"


class ResetWithoutIds(Returns):
    def reset(self, trajectories):
        pass


class ResetIdsByKeyword(Returns):
    def reset(self, trajectories, *, env_ids=None):
        pass


class CallWithoutDq(Returns):
    def __call__(self, t, q):
        return self.tau


PROTOCOL = "the protocol is reset(trajectories, env_ids=None) and __call__(t, q, dq) -> (N, 3) torques [Nm]"


@pytest.mark.parametrize(
    ("controller", "problem"),
    [
        (ResetWithoutIds, "its reset(trajectories) cannot be called as reset(trajectories, env_ids)"),
        (
            ResetIdsByKeyword,
            "its reset(trajectories, *, env_ids=None) cannot be called as reset(trajectories, env_ids)",
        ),
        (CallWithoutDq, "its __call__(t, q) cannot be called as __call__(t, q, dq)"),
    ],
)
def test_a_method_that_cannot_take_the_protocols_arguments_is_refused_when_built(controller, problem):
    with pytest.raises(UsageError) as raised:
        checked("my_ctrl:C", controller(None))
    assert str(raised.value) == f"controller my_ctrl:C: {problem}; {PROTOCOL}"


def test_a_folder_named_as_the_controllers_file_says_it_is_a_folder(tmp_path):
    with pytest.raises(UsageError) as raised:
        load_factory(f"{tmp_path}:X")
    assert (
        str(raised.value)
        == f"controller {tmp_path}:X: {tmp_path} is a folder; name a Python file in it, {tmp_path}/FILE.py:ATTR"
    )


def test_a_missing_package_of_a_dotted_module_name_says_no_module(monkeypatch):
    monkeypatch.setattr(sys, "path", list(sys.path))  # load_factory puts the current folder first
    message = "controller no_such_package.mod:X: no module 'no_such_package.mod' in the current folder or on PYTHONPATH"
    with pytest.raises(UsageError) as raised:
        load_factory("no_such_package.mod:X")
    assert str(raised.value) == message


def gain(text):
    return int(text)  # raises for a text that is no number


class RaisesInAHelper(Returns):
    def __call__(self, t, q, dq):
        return q * gain("x")


class RaisesInNumpy(Returns):
    def __call__(self, t, q, dq):
        return np.linalg.solve(np.zeros((len(q), 3, 3)), dq)  # numpy raises: the line here is named


class RaisesInReset(Returns):
    def reset(self, trajectories, env_ids=None):
        raise KeyError("path")


def line_of(function, text: str) -> int:
    """The number of the line of ``function`` that holds ``text``."""
    import inspect

    lines, first = inspect.getsourcelines(function)
    return first + next(k for k, line in enumerate(lines) if text in line)


def test_an_error_in_the_users_code_names_its_innermost_line_on_one_line(monkeypatch):
    monkeypatch.chdir(Path(__file__).parent)  # the file's path is then shown as its name
    q, dq, t = np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2)
    here = "test_user_controllers.py"
    cases = [
        (lambda: checked("c:C", RaisesInAHelper(None))(t, q, dq), gain, "int(text)", "gain"),
        (lambda: checked("c:C", RaisesInNumpy(None))(t, q, dq), RaisesInNumpy.__call__, "solve", "__call__"),
        (lambda: checked("c:C", RaisesInReset(None)).reset([], None), RaisesInReset.reset, "raise", "reset"),
    ]
    for call, function, text, name in cases:
        with pytest.raises(UsageError) as raised:
            call()
        message = str(raised.value)
        assert "\n" not in message and message.endswith(f" (at {here}:{line_of(function, text)}, in {name})")
    where = f"{here}:{line_of(RaisesInReset.reset, 'raise')}"
    assert message == f"controller c:C: reset(trajectories, env_ids) raised KeyError: 'path' (at {where}, in reset)"
