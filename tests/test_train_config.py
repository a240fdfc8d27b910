"""puma-train's configs and CLI: validation with exact messages, overrides, the help and the check.

The configs are checked against configs/sac_smoke.yaml (1 s episodes, [16, 16] networks).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import fields, replace
from pathlib import Path

import pytest
import yaml
from train_helpers import ROOT, SMOKE, write_yaml

from puma_env.trajectories import PRESET_NAMES
from train.training.artifacts import EvalRow, append_eval_row
from train.training.cli import main
from train.training.config import (
    ACTIVATIONS,
    EnvConfig,
    SACConfig,
    TrainConfig,
    dump_config,
    from_mapping,
    load_config,
    reference,
)


def test_shipped_configs_are_valid() -> None:
    torque = load_config(ROOT / "configs" / "sac_torque.yaml")
    residual = load_config(ROOT / "configs" / "sac_residual.yaml")
    assert torque.env.action_mode == "torque" and torque.sac.gamma == 0.98
    assert residual.env.action_mode == "residual" and residual.env.payload_range == (0.0, 2.0)
    # The same SAC, except that the residual policy starts at action 0 (the base controller alone)
    # and the torque policy's learning rate decays.
    assert residual.sac.policy_kwargs.zero_initial_mean and not torque.sac.policy_kwargs.zero_initial_mean
    assert (torque.sac.learning_rate_schedule, residual.sac.learning_rate_schedule) == ("linear", "constant")
    same = dataclasses.replace(residual.sac, policy_kwargs=torque.sac.policy_kwargs, learning_rate_schedule="linear")
    assert same == torque.sac
    assert residual.env.residual_controller == "osc_observer"
    assert torque.out_dir != residual.out_dir
    for config in (torque, residual):
        assert from_mapping(TrainConfig, yaml.safe_load(dump_config(config))) == config


def test_unknown_key_names_its_path_and_the_valid_keys(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", {"sac": {"learning_rat": 1.0e-4}})
    valid = ", ".join(f.name for f in fields(SACConfig))
    with pytest.raises(ValueError) as error:
        load_config(path)
    assert str(error.value) == f"unknown config key 'sac.learning_rat'; valid keys at 'sac': {valid}"

    with pytest.raises(ValueError) as error:
        load_config(SMOKE, ["env.reward_weights.positon=2"])
    assert str(error.value) == (
        "unknown config key 'env.reward_weights.positon'; valid keys at 'env.reward_weights': "
        "position, position_scale, orientation, orientation_scale, effort, smoothness"
    )
    with pytest.raises(ValueError) as error:
        load_config(write_yaml(tmp_path / "top.yaml", {"total_step": 5}))
    valid_top = ", ".join(f.name for f in fields(TrainConfig))
    assert str(error.value) == f"unknown config key 'total_step'; valid keys at the top level: {valid_top}"


SAC_KEYS = [f.name for f in fields(SACConfig)]
TRAJECTORY_NAMES = [*PRESET_NAMES, "random"]


# Each message whole: the library's one wording (puma_env.validation), with the key's dotted path.
@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sac.batch_size=big", "sac.batch_size must be a whole number, got 'big'"),
        ("sac.batch_size=64.0", "sac.batch_size must be a whole number, got 64.0"),
        ("total_steps=-5", "total_steps must be a whole number >= 1, got -5"),
        ("sac.learning_rate=fast", "sac.learning_rate must be a finite number, got 'fast'"),
        ("sac.gamma=1.5", "sac.gamma must be a finite number in [0, 1), got 1.5"),
        ("sac.gamma=1", "sac.gamma must be a finite number in [0, 1), got 1.0"),
        ("sac.gradient_steps=0", "sac.gradient_steps must be a whole number >= 1 or -1, got 0"),
        ("max_minutes=0", "max_minutes must be a finite number > 0 or null, got 0.0"),
        ("out_dir=' '", "out_dir must be a non-empty folder name, got ' '"),
        ("total_steps=true", "total_steps must be a whole number, got True"),
        ("save_replay_buffer=1", "save_replay_buffer must be true or false, got 1"),
        ("vec_env=threads", "vec_env must be one of ['native', 'dummy', 'subproc'], got 'threads'"),
        (
            "sac.policy_kwargs.activation=sigmoid",
            f"sac.policy_kwargs.activation must be one of {list(ACTIVATIONS)}, got 'sigmoid'",
        ),
        (
            "sac.policy_kwargs.net_arch=[16,0]",
            "sac.policy_kwargs.net_arch must be a non-empty list of layer sizes >= 1, got [16, 0]",
        ),
        ("sac.policy_kwargs.net_arch=16", "sac.policy_kwargs.net_arch must be a list of whole numbers, got 16"),
        (
            "sac.ent_coef=auto_x",
            "sac.ent_coef must be a finite number > 0, 'auto' or 'auto_<initial value > 0>', got 'auto_x'",
        ),
        (
            "env.payload_range=[2.0,1.0]",
            "env.payload_range must be a pair 0 <= low <= high of finite numbers, got [2.0, 1.0]",
        ),
        (
            "env.inertia_scale_range=[0,1.2]",
            "env.inertia_scale_range must be a pair 0.1 <= low <= high <= 10 of finite numbers, got [0.0, 1.2]",
        ),
        ("env.sensors=camera", "env.sensors must be one of ['encoders', 'encoders+tracker'], got 'camera'"),
        (
            "env.robot_model=nowhere.yaml",
            "env.robot_model: robot model must be one of ['seed', 'pumasim'] or a model file path, "
            "got 'nowhere.yaml' (no such file)",
        ),
        ("env.action_mode=position", "env.action_mode must be one of ['torque', 'residual'], got 'position'"),
        (
            "env.trajectory=spiral",
            f"env.trajectory must be a preset name, one of {TRAJECTORY_NAMES}, or a mapping, got 'spiral'",
        ),
        (
            "env.reward_weights.position_scale=0",
            "env.reward_weights: reward weight position_scale must be a finite number > 0 [m], got 0.0",
        ),
        ("env.error_observation_gain=0", "env.error_observation_gain must be a finite number > 0, got 0.0"),
        ("env.observation_noise_scale=10", "env.observation_noise_scale must be a finite number in [0, 5], got 10.0"),
        ("env.reset_noise_scale=-0.1", "env.reset_noise_scale must be a finite number in [0, 3.14159], got -0.1"),
        ("env.residual_scale=1e307", "env.residual_scale must be a finite number in [0, 2], got 1e+307"),
        ("env.error_observation_gain=.nan", "env.error_observation_gain must be a finite number, got nan"),
        ("sac.target_entropy=low", "sac.target_entropy must be a finite number or 'auto', got 'low'"),
        (
            "sac.ent_coef=auto_inf",
            "sac.ent_coef must be a finite number > 0, 'auto' or 'auto_<initial value > 0>', got 'auto_inf'",
        ),
        (
            "sac.ent_coef=auto_0",
            "sac.ent_coef must be a finite number > 0, 'auto' or 'auto_<initial value > 0>', got 'auto_0'",
        ),
        (
            "sac.ent_coef=auto_1_2",
            "sac.ent_coef must be a finite number > 0, 'auto' or 'auto_<initial value > 0>', got 'auto_1_2'",
        ),
        ("sac.target_entropy=.inf", "sac.target_entropy must be a finite number or a string, got inf"),
        (
            "sac.learning_rate_schedule=cosine",
            "sac.learning_rate_schedule must be one of ['constant', 'linear'], got 'cosine'",
        ),
        ("sac=3", f"sac must be a mapping with keys {SAC_KEYS}, got 3"),
        ("seed=4294967296", "seed must be a whole number <= 4294967295 (NumPy's largest seed), got 4294967296"),
    ],
)
def test_wrong_values_are_named_in_the_librarys_wording(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value) == message


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("env.trajectory={type: circle, radius: -1}", "env.trajectory: trajectory type 'circle': radius"),
        ("env.trajectory={distribution: {speed: [0.3, 0.1]}}", "env.trajectory: speed must be a pair of finite"),
        ("env.trajectory={distribution: {sped: [0.1, 0.3]}}", "env.trajectory: unknown path distribution key(s)"),
        ("env.trajectory={distribution: {speed: [0.1, 0.3]}, radius: 1}", "env.trajectory: expected {distribution:"),
    ],
)
def test_wrong_values_are_named(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value).startswith(message), str(error.value)


def test_numeric_strings_and_overrides_are_parsed() -> None:
    overrides = ["sac.learning_rate=1e-4", "sac.policy_kwargs.net_arch=[8, 8, 8]", "env.payload_range=[0, 2]",
                 "sac.ent_coef=auto_0.1", "env.payload_range=null"]  # fmt: skip
    config = load_config(SMOKE, overrides)
    assert config.sac.learning_rate == 1e-4
    assert config.sac.policy_kwargs.net_arch == (8, 8, 8)
    assert config.sac.ent_coef == "auto_0.1"
    assert config.env.payload_range is None  # the later override wins
    assert config.sac.buffer_size == 1000  # untouched keys keep the file's value


# The edges a rule takes in, and a --set with spaces around its "=".
@pytest.mark.parametrize(
    ("file", "overrides", "key", "value"),
    [
        ("sac_smoke", ["sac.batch_size=64", "sac.buffer_size=64"], "sac.buffer_size", 64),  # one batch fills it
        ("ppo_smoke", ["ppo.gae_lambda=1"], "ppo.gae_lambda", 1.0),
        ("sac_smoke", ["total_steps = 400"], "total_steps", 400),
    ],
    ids=["buffer_size=batch_size", "gae_lambda=1", "spaces around ="],
)
def test_values_on_the_edge_of_a_rule_are_taken(file: str, overrides: list[str], key: str, value: object) -> None:
    node: object = load_config(ROOT / "configs" / f"{file}.yaml", overrides)
    for name in key.split("."):
        node = getattr(node, name)
    assert node == value


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sac.learning_rate", "--set expects KEY.PATH=VALUE"),
        ("=3", "--set expects KEY.PATH=VALUE"),
        ("sac..gamma=0.9", "--set expects KEY.PATH=VALUE"),
        ("total_steps.more=1", "--set total_steps.more: 'total_steps' holds 300, not a section"),
        ("sac.gamma=[0.9", "--set sac.gamma: the value '[0.9' is not valid YAML"),
    ],
)
def test_bad_override_syntax(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value).startswith(message), str(error.value)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "sac.gamma=[0.9",
            "--set sac.gamma: the value '[0.9' is not valid YAML (line 1, column 5: while parsing a flow sequence "
            "expected ',' or ']', but got '<stream end>')",
        ),
        (
            "sac={gamma: 0.9, gamma: 0.8}",
            "--set sac: the value '{gamma: 0.9, gamma: 0.8}' is not valid YAML (line 1, column 14: while "
            "constructing a mapping found the key 'gamma' twice (first on line 1))",
        ),
    ],
)
def test_a_set_value_that_is_not_yaml_is_named_as_a_file_would_be(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value) == message  # the gist and its column, without PyYAML's "<unicode string>" snippet


def test_frozen_configs_validate_when_built_directly() -> None:
    with pytest.raises(ValueError, match=r"^tau must be a finite number in \(0, 1\], got 0.0$"):
        SACConfig(tau=0.0)
    with pytest.raises(ValueError, match=r"^frame_skip must be a whole number >= 1, got 0$"):
        EnvConfig(frame_skip=0)
    config = TrainConfig()
    with pytest.raises(AttributeError):
        config.seed = 1  # type: ignore[misc]
    assert replace(config, seed=3).seed == 3


# --- the CLI ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--set", "sac.learning_rat=1e-4"], "unknown config key 'sac.learning_rat'; valid keys at 'sac': "),
        (["--set", "total_steps=-1"], "total_steps must be a whole number >= 1, got -1"),
        (["--set", "nonsense"], "--set expects KEY.PATH=VALUE"),
        # Before: the run trained and wrote no eval.csv nor best/, the files it is for.
        (
            ["--set", "eval_freq=1000"],
            "eval_freq must be at most total_steps = 300 (a run that never evaluates "
            "writes no eval.csv or best/best_model.zip), got 1000",
        ),
        (["--check", "--set", "eval_freq=301"], "eval_freq must be at most total_steps = 300"),
    ],
)
def test_cli_reports_a_bad_config_in_one_line(argv, needle, capsys, tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "never"), *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("puma-train: error: ")
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "never").exists()  # nothing was started


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (None, "{path}: cannot read it (No such file or directory)"),
        ("sac: [1, 2\n", "{path}: not valid YAML (line 2, column 1: while parsing a flow sequence expected ',' or ']'"),
        ("sac:\n  gamma: 0.9\n bad: 1\n", "{path}: not valid YAML (line 3, column 2: "),
        ("- 1\n- 2\n", "{path}: expected a mapping of config keys at the top level, got [1, 2]"),
        (
            "total_steps: 300\nseed: 1\ntotal_steps: 400\n",
            "{path}: not valid YAML (line 3, column 1: while constructing a mapping found the key 'total_steps' "
            "twice (first on line 1))",
        ),
        (  # a second section would silently drop the first one's settings
            "sac:\n  gamma: 0.9\nsac:\n  tau: 0.1\n",
            "{path}: not valid YAML (line 3, column 1: while constructing a mapping found the key 'sac' twice",
        ),
    ],
)
def test_cli_names_the_file_and_line_of_a_missing_or_broken_file(
    text: str | None, message: str, capsys, tmp_path: Path
) -> None:
    path = tmp_path / "config.yaml"
    if text is not None:
        path.write_text(text, encoding="utf-8")
    with pytest.raises(SystemExit) as exit_:
        main([str(path), "--out", str(tmp_path / "never")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "<unicode string>" not in err and "Traceback" not in err
    assert err.startswith("puma-train: error: " + message.format(path=path)), err
    assert not (tmp_path / "never").exists()


def test_a_resume_names_a_broken_config_yaml_of_the_run_folder(capsys, tmp_path: Path) -> None:
    saved = tmp_path / "run" / "config.yaml"
    saved.parent.mkdir()
    saved.write_text("total_steps: [300\n", encoding="utf-8")
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(saved.parent), "--resume"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.startswith(f"puma-train: error: {saved}: not valid YAML (line 2, column 1: ")


def test_a_resume_names_the_run_folders_config_yaml_when_a_key_in_it_is_wrong(capsys, tmp_path: Path) -> None:
    saved = tmp_path / "run" / "config.yaml"
    saved.parent.mkdir()
    saved.write_text(dump_config(load_config(SMOKE)) + "old_key: 1\n", encoding="utf-8")  # e.g. an older version's
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(saved.parent), "--resume", "--check"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.startswith(f"puma-train: error: {saved}: unknown config key 'old_key'; valid keys")


def test_cli_help_explains_every_key(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for option in ("--set", "--out", "--resume", "--check"):
        assert option in out
    for line in reference():
        assert line.split(" ")[0] in out


def test_the_help_lists_the_columns_eval_csv_is_written_with(capsys, tmp_path: Path) -> None:
    written = tmp_path / "eval.csv"
    append_eval_row(
        written, EvalRow(timesteps=1, mean_return=0.0, mean_length=1.0, tracking_rms_mm=1.0, max_error_mm=1.0)
    )
    header = written.read_text(encoding="utf-8").splitlines()[0].split(",")
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    listed = re.search(r"eval\.csv \(a row per evaluation; columns: ([^)]*)\)", out)
    assert listed is not None, out
    assert listed.group(1).split(", ") == header
    assert "vecnormalize.pkl (with normalize" in out  # a normalized run's statistics, beside each model


def test_a_shipped_configs_path_outside_a_checkout_is_the_shipped_config(
    capsys, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from puma_env.resources import configs_dir

    monkeypatch.chdir(tmp_path)  # an empty folder: no configs/ here, as the README's lines run elsewhere
    assert main(["configs/sac_torque.yaml", "--check"]) == 0
    printed = capsys.readouterr()
    assert (
        printed.err
        == f"puma-train: no configs/sac_torque.yaml here; the shipped one: {configs_dir() / 'sac_torque.yaml'}\n"
    )
    assert main(["sac_torque", "--check"]) == 0
    assert capsys.readouterr().out == printed.out  # the same config
    # Another path to a shipped config's name is not read as the shipped one: it names what to pass.
    with pytest.raises(SystemExit) as exit_:
        main(["my/sac_torque.yaml", "--check"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("puma-train: error: my/sac_torque.yaml: no such file"), err
    assert "pass 'sac_torque' instead of the path" in err


def test_cli_check_prints_the_resolved_config(capsys) -> None:
    assert main([str(SMOKE), "--check", "--set", "seed=7"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed["seed"] == 7 and printed["sac"]["policy_kwargs"]["net_arch"] == [16, 16]


def test_cli_check_with_seeds_prints_each_seeds_config(capsys, tmp_path: Path) -> None:
    seeds = ["--seeds", "3", "4", "--out", str(tmp_path), "--set", "total_steps=40", "--set", "eval_freq=20"]
    assert main([str(SMOKE), "--check", *seeds]) == 0
    printed = list(yaml.safe_load_all(capsys.readouterr().out))
    assert [(c["seed"], c["out_dir"], c["total_steps"]) for c in printed] == [
        (3, str(tmp_path / "seed_3"), 40),
        (4, str(tmp_path / "seed_4"), 40),
    ]
    assert not any(tmp_path.iterdir())  # only checked
