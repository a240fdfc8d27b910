"""``puma-identify``'s replay of the log's law on the identified plant (its rows, its windows, a
delayed torque, the log's period it steps at), the rows the law is fitted on and the joint fit's
standard errors: on the shipped log's step (its rows 4400-5000, ``tests/step_logs.py``) and on
cases small enough to work out by hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from step_logs import write_short_log

from puma_env.identification.fit import Identified, fit_law, identify
from puma_env.identification.log import StepLog, read_step_log
from puma_env.identification.lsq import hac_stderr
from puma_env.identification.replay import Law, replay
from puma_env.model import load_model


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> StepLog:
    return read_step_log(write_short_log(tmp_path_factory.mktemp("log") / "step.tsv"))


@pytest.fixture(scope="module")
def result(log) -> Identified:
    return identify(log)


def test_the_replay_holds_back_the_rows_after_the_fit_window_against_the_logs_next_rows(log, result):
    run, k = result.replay, log.step_index
    assert (len(run.time), run.fit_rows) == (397, 124)  # 0.8 s and 0.25 s of the log's 2.0142 ms
    held = slice(124, None)
    assert run.windows() == {"rise (fit)": slice(0, 124), "settling (held back)": held, "all": slice(None)}
    np.testing.assert_array_equal(run.log_q, log.q[k + 1 : k + 398])  # each row: the state after its step
    # What puma-identify prints as held back on the whole log (docs/results/identified/identify.txt).
    np.testing.assert_allclose(run.rms(held) * 1e3, [0.43, 0.65, 0.10], rtol=0.2)  # mrad


def test_a_delayed_replay_first_drives_the_plant_with_the_torque_before_the_step(log):
    plant = load_model(plant="pumasim")
    delayed = replay(plant, Law(plant), log, duration=0.01, delay=1)
    k = log.step_index
    assert np.abs(log.torque[k] - log.torque[k - 1]).max() > 10.0  # Nm: the step's torque is another
    model = plant.__copy__()
    model.opt.timestep = log.control_period / 2
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.ctrl[:] = log.q[k], log.dq[k], log.torque[k - 1]
    mujoco.mj_forward(model, data)
    mujoco.mj_step(model, data, nstep=2)
    np.testing.assert_allclose(delayed.q[0], data.qpos, rtol=0, atol=1e-12)


def test_the_law_is_fitted_on_the_replay_windows_rows(log):
    short = identify(log, 0.25, 0.5)
    assert len(short.replay.time) == round(0.5 / log.control_period)
    model = short.model
    np.testing.assert_array_equal(short.law.rms, fit_law(log, model, 0.5).rms)
    for other in (0.25, 0.8):  # the fit window's rows, the default replay's
        assert not np.array_equal(short.law.rms, fit_law(log, model, other).rms)


def test_the_control_period_is_the_mean_step_of_jittered_times():
    rows = np.zeros((5, 3))
    log = StepLog(np.array([0.0, 0.001, 0.003, 0.006, 0.008]), rows, rows, rows, rows, rows, rows)
    assert log.control_period == pytest.approx(0.002)  # not the first step's 0.001 s


def test_the_joint_fits_standard_errors_are_the_printed_ones(result):
    """The ± puma-identify prints on the shipped log (docs/results/identified/identify.txt): per
    joint viscous, Coulomb and, on joint 1, its extra inertia; Newey-West over the residuals' 15
    rows of correlation."""
    printed = [[0.342, 0.221, 0.028], [0.183, 0.095], [0.070, 0.064]]
    for stderr, expected in zip(result.joint_stats["stderr"], printed, strict=True):
        np.testing.assert_allclose(stderr.astype(float), expected, rtol=0.05)


def test_newey_west_sums_each_rows_scores_and_weights_their_lags_by_bartlett():
    """One coefficient (a column of ones), four equations on the log's rows 10, 11, 11, 12 with the
    residuals 1, 2, 1, 3: the rows' scores are 1, 3, 3, their sum of squares 19 and the lag-1 products
    1 * 3 + 3 * 3 = 12, at Bartlett's weight 1 - 1/2 for lags = 1. The variance is bread (1/4) times
    meat (19 + 0.5 * 2 * 12 = 31) times bread, times m / (m - p) = 4/3: 31/12; without the lag (White's)
    19/12."""
    a, r, time = np.ones((4, 1)), np.array([1.0, 2.0, 1.0, 3.0]), np.array([10, 11, 11, 12])
    assert hac_stderr(a, r, time, lags=1)[0] == pytest.approx(np.sqrt(31 / 12), rel=1e-12)
    assert hac_stderr(a, r, time, lags=0)[0] == pytest.approx(np.sqrt(19 / 12), rel=1e-12)
