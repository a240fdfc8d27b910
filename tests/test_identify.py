"""``puma-identify``: a robot model from a log in the course simulator's format, and what loads it."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import yaml
from step_logs import STEP_ROW, edited_log, write_short_log

import puma_env
from controllers import make_controller
from puma_env.identification.fit import MOVING_SPEED, identify, move_rows
from puma_env.identification.log import LogError, read_step_log
from puma_env.model import load_model
from puma_env.puma560 import PUMA560, PUMASIM_JOINTS, MotorInertia
from puma_env.robot_model import load_robot_model
from train.identify import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def short_log(tmp_path_factory) -> Path:
    return write_short_log(tmp_path_factory.mktemp("log") / "step.tsv")


@pytest.fixture(scope="module")
def model_file(short_log, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("model") / "model.yaml"
    assert main([str(short_log), "--out", str(out)]) == 0
    return out


def test_the_shipped_log_gives_the_course_simulator(short_log):
    result = identify(read_step_log(short_log))
    np.testing.assert_allclose(result.geometry.geometry, PUMA560, atol=5e-5)
    assert result.joints.placement is MotorInertia.LINK
    assert result.placement_rms[MotorInertia.ARMATURE] > 5 * result.placement_rms[MotorInertia.LINK]
    np.testing.assert_allclose(result.joints.viscous, PUMASIM_JOINTS.viscous, rtol=0.01)
    np.testing.assert_allclose(result.joints.coulomb, PUMASIM_JOINTS.coulomb, rtol=0.03)
    assert result.extra_joints == (0,)
    assert result.joint_stats["lags"] == 15  # rows of the residuals' correlation (the module doc)
    assert result.joints.extra_inertia[0] == pytest.approx(PUMASIM_JOINTS.extra_inertia[0], abs=0.02)
    np.testing.assert_allclose(result.law.kp, 400.0, atol=0.05)
    held_back = result.replay.rms(result.replay.windows()["settling (held back)"])
    assert np.all(held_back < 1e-3)  # rad
    log = read_step_log(short_log)
    speeds = np.abs(log.dq[move_rows(log, 0.25)])
    assert speeds[speeds > 0].min() == pytest.approx(8.19e-4)  # joint 1 breaking away: a moving row
    assert speeds[speeds > 0].min() > MOVING_SPEED


def test_the_cli_prints_the_fit_and_writes_a_model_that_loads(model_file, short_log, capsys):
    assert main([str(short_log), "--out", str(model_file)]) == 0
    out = capsys.readouterr().out
    for text in ("geometry", "residual RMS", "held back 0.25-0.8 s", "kept from the nominal model", "wrote"):
        assert text in out, text
    widths = {line: len(line) for line in out.splitlines()}
    assert max(widths.values()) <= 100, max(widths, key=widths.get)  # a terminal's 100 columns
    joint_lines = [line for line in out.splitlines() if line.startswith("  joint ")]
    assert len(joint_lines) == 3 and "extra inertia" in out and out.count("residual RMS") == 5
    data = yaml.safe_load(model_file.read_text())
    assert data["joints"]["placement"] == "link"
    identified = load_robot_model(model_file)
    controller = make_controller("osc_observer", model=model_file)
    pumasim = load_model(plant="pumasim")
    q, dq = np.array([0.2, 0.9, -1.0]), np.array([0.3, -0.2, 0.5])
    mass, bias = controller.nominal.dynamics(q, dq)
    data_ = mujoco.MjData(identified)
    data_.qpos[:], data_.qvel[:] = q, dq
    mujoco.mj_forward(identified, data_)
    np.testing.assert_allclose(bias, data_.qfrc_bias, atol=1e-10)  # the controller's model is the file's
    reference = np.zeros((3, 3))
    data_ = mujoco.MjData(pumasim)
    data_.qpos[:] = q
    mujoco.mj_forward(pumasim, data_)
    mujoco.mj_fullM(pumasim, data_, reference)
    np.testing.assert_allclose(mass, reference, rtol=0.01)  # and close to the course simulator's
    env = gym.make(puma_env.ENV_ID, plant="pumasim", robot_model=str(model_file))
    _, info = env.reset(seed=0)
    assert np.linalg.norm(info["x_measured"][:2] - info["x"][:2]) < 1e-4
    env.close()


def test_the_cli_prints_on_the_shipped_log_what_the_docs_show(tmp_path, monkeypatch, capsys):
    """docs/results/identified/identify.txt is what docs/examples/regenerate.sh's puma-identify line
    printed: that line's command, from the repository's root, prints it again (but for the file it
    wrote): the geometry, the law's kp then kv, the placement and its residuals, the joints' ± (their
    correlation-robust standard errors), the fitted then the held-back replay and the joints without
    an extra inertia."""
    (line,) = [
        line for line in (ROOT / "docs/examples/regenerate.sh").read_text().splitlines() if "puma-identify" in line
    ]
    command, printed = line.split(" > ")
    argv = shlex.split(command)[1:]
    written, argv[argv.index("--out") + 1] = argv[argv.index("--out") + 1], str(tmp_path / "model.yaml")
    monkeypatch.chdir(ROOT)
    assert main(argv) == 0
    expected = (ROOT / printed).read_text().replace(f"\nwrote {written}\n", f"\nwrote {tmp_path / 'model.yaml'}\n")
    assert capsys.readouterr().out.splitlines() == expected.splitlines()


@pytest.mark.parametrize(("fit", "replay"), [(0.25, float("inf")), (0.0, 0.8), (0.25, 0.25)])
def test_identify_needs_a_finite_replay_window_beyond_a_positive_fit_window(fit, replay, short_log):
    with pytest.raises(LogError, match=re.escape(f"need finite 0 < fit duration < replay duration, got {fit:g} s")):
        identify(read_step_log(short_log), fit, replay)


def test_observer_osc_on_the_identified_file_tracks_the_course_simulator(model_file):
    env = gym.make(puma_env.ENV_ID, plant="pumasim", trajectory="circle")
    _, info = env.reset(seed=0)
    controller = make_controller("osc_observer", model=model_file)
    controller.reset(env.unwrapped.trajectory)
    errors, done = [], False
    while not done:
        tau = controller(info["time"], info["q"], info["dq"])
        _, _, terminated, truncated, info = env.step(tau / env.unwrapped.torque_limits)
        errors.append(info["position_error"])
        done = terminated or truncated
    env.close()
    assert np.sqrt(np.mean(np.square(errors[50:]))) < 1e-4  # after the circle's start-up jump


def test_the_help_says_what_it_does(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "\nA robot model from a log in the course simulator's format.\n" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--replay-seconds", "inf"], "need finite 0 < --fit-seconds < --replay-seconds, got 0.25, inf"),
        (["--fit-seconds", "0.001"], "--fit-seconds 0.001 is too short: the fit window holds 0 rows after the step"),
    ],
)
def test_bad_windows_get_one_line(args, message, short_log, tmp_path, capsys):
    assert main([str(short_log), "--out", str(tmp_path / "model.yaml"), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("puma-identify: error: ") and message in err, err
    assert not (tmp_path / "model.yaml").exists()


@pytest.mark.parametrize("during", ["the fit", "the write"])
def test_ctrl_c_during_the_fit_or_the_write_gets_one_line_and_keeps_the_model_file(
    during, short_log, tmp_path, capsys, monkeypatch
):
    # Before: a traceback (puma-identify had no Ctrl-C handler).
    import os
    import signal

    from puma_env.files import atomic_write
    from train import identify as cli

    def ctrl_c() -> None:  # a real SIGINT: the KeyboardInterrupt comes as Python takes it, in this frame
        os.kill(os.getpid(), signal.SIGINT)

    if during == "the fit":
        fit = cli.identify
        monkeypatch.setattr(cli, "identify", lambda *args: (ctrl_c(), fit(*args))[1])
    else:  # half of the model file in the temporary file when the Ctrl-C comes

        def half_then_ctrl_c(path, text):
            return atomic_write(path, lambda tmp: (tmp.write_text(text[: len(text) // 2]), ctrl_c()))

        monkeypatch.setattr(cli, "atomic_write_text", half_then_ctrl_c)
    out = tmp_path / "model.yaml"
    out.write_text("the model from before\n")
    try:
        code = main([str(short_log), "--out", str(out)])
    except KeyboardInterrupt:  # fails the test, not the session
        pytest.fail("the Ctrl-C went through: a traceback")
    assert code == 130
    printed, err = capsys.readouterr()
    assert err == "puma-identify: interrupted; nothing was written\n"
    assert "wrote" not in printed
    assert out.read_text() == "the model from before\n"
    assert [p.name for p in tmp_path.iterdir()] == ["model.yaml"]  # no temporary file left


def test_a_log_ending_before_the_replay_window_is_replayed_to_its_end(short_log, tmp_path, capsys):
    path = edited_log(tmp_path, short_log, lambda rows: rows.__delitem__(slice(STEP_ROW + 160, None)))
    assert main([str(path), "--out", str(tmp_path / "model.yaml")]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "nan" not in out
    assert "held back 0.25-0.32 s" in out, out  # the log's 160 rows after the step, not the 0.8 s asked for


def test_the_log_is_never_overwritten_and_a_failed_write_leaves_no_file(short_log, tmp_path, capsys, monkeypatch):
    log = tmp_path / "log.tsv"
    log.write_text(short_log.read_text())
    assert main([str(log), "--out", str(log)]) == 2
    assert "is the log itself" in capsys.readouterr().err
    assert log.read_text() == short_log.read_text()

    def fail(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("os.replace", fail)
    out = tmp_path / "model.yaml"
    assert main([str(log), "--out", str(out)]) == 2
    assert "cannot write it (No space left on device)" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.tsv"]  # no model.yaml, half-written or not


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("geometry: {a2: 0.4}\n", "missing key(s) joints"),
        ("geometry: {a2: 0.43, a3: 0, d4: 0.43}\njoints: {}\n", "geometry must have exactly the keys a2, a3, d4, l3"),
        (
            "geometry: {a2: 0.43, a3: 0, d4: 0.43, l3: 0.16}\njoints: {viscous: [1, 2]}\n",
            "joints.viscous must be a list of 3 finite numbers >= 0",
        ),
        (
            "geometry: {a2: 0.43, a3: 0, d4: 0.43, l3: 0.16}\njoints: {placement: rotor}\n",
            "joints.placement must be one of ['armature', 'link']",
        ),
        (
            "geometry: {a2: 0.43, a3: 0, d4: 0.43, l3: 0.16}\njoints: {viscous: [-20, 0, 0]}\n",
            "joints.viscous must be a list of 3 finite numbers >= 0, got [-20, 0, 0]",
        ),
        (
            "geometry: {a2: 0.43, a3: true, d4: 0.43, l3: 0.16}\njoints: {}\n",
            "geometry.a3 must be a finite number in [-10, 10] [m], got True",
        ),
        (
            "geometry: {a2: 0.43, a3: 0, d4: 0.43, l3: -0.16}\njoints: {}\n",
            "geometry.l3 must be a finite number in [0.001, 10] [m], got -0.16",
        ),
        (
            "geometry: {a2: 0.43, a3: 0, d4: 0.43, l3: 0.16}\njoints: {viscuous: [1, 2, 3]}\n",
            "joints must be a mapping with keys among motor_inertia, placement, viscous, coulomb, extra_inertia",
        ),
    ],
)
def test_a_bad_model_file_is_named(text, message, tmp_path):
    path = tmp_path / "model.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=re.escape(message)):
        make_controller("osc", model=path)


GOOD_MODEL = "geometry: {a2: 0.43, a3: -0.02, d4: 0.43, l3: 0.16}\njoints: {motor_inertia: [1.0, 0.5, 0.2]%s}\n"
Q = np.array([0.2, 0.9, -1.0])


def _mass_matrix(model: mujoco.MjModel) -> np.ndarray:
    data, mass = mujoco.MjData(model), np.zeros((3, 3))
    data.qpos[:] = Q
    mujoco.mj_forward(model, data)
    mujoco.mj_fullM(model, data, mass)
    return mass


def test_a_model_file_without_a_placement_has_the_motor_inertia_on_the_links(tmp_path):
    masses = {}
    for name, placement in (("none", ""), ("link", ", placement: link"), ("armature", ", placement: armature")):
        (tmp_path / f"{name}.yaml").write_text(GOOD_MODEL % placement)
        masses[name] = _mass_matrix(load_robot_model(tmp_path / f"{name}.yaml"))
    np.testing.assert_array_equal(masses["none"], masses["link"])
    assert not np.allclose(masses["link"], masses["armature"])  # the placement shows in M


def test_a_model_file_path_may_start_at_home(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    (tmp_path / "m.yaml").write_text(GOOD_MODEL % "")
    mass, _ = make_controller("osc", model="~/m.yaml").nominal.dynamics(Q, np.zeros(3))
    np.testing.assert_allclose(mass, _mass_matrix(load_robot_model(tmp_path / "m.yaml")), atol=1e-12)


def test_the_fit_window_and_the_replay_split_share_one_row_count(short_log):
    """0.2511 s is 124.67 periods: the fit takes 125 rows after the step, so the replay's first 125
    rows are the fitted ones (not the 124 whose time is within 0.2511 s)."""
    log = read_step_log(short_log)
    result = identify(log, fit_duration=0.2511)
    assert move_rows(log, 0.2511).size == 125
    assert result.replay.windows()["rise (fit)"] == slice(0, 125)


@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("", "--out must be a non-empty file name, got ''"),
        (" ", "--out must be a non-empty file name, got ' '"),
        ("{tmp}/f/x.yaml", "--out {tmp}/f/x.yaml: {tmp}/f is a file, not a folder"),
        ("{tmp}", "--out {tmp} is a folder; give a file path"),
    ],
)
def test_an_out_path_it_cannot_write_is_one_line_before_the_fit(out, message, short_log, tmp_path, capsys):
    (tmp_path / "f").write_text("a file")
    assert main([str(short_log), "--out", out.format(tmp=tmp_path)]) == 2
    printed = capsys.readouterr()
    assert printed.out == ""  # refused before the fit, not after its report
    assert printed.err == f"puma-identify: error: {message.format(tmp=tmp_path)}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]
