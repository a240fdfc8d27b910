"""puma-eval's inputs that name nothing it can use, each one line on stderr and the run's folder left
as it was: a model without the config it was trained with, a junk VecNormalize file beside a good
model, an empty --out or --video, and a scorecard set that cannot be written in full."""

from __future__ import annotations

import shutil

import pytest
from eval_runs import run

from train.evaluation import cli as evaluate
from train.evaluation.specs import POLICIES_DIR, shown_path

QUICK = ["--controllers", "osc", "--scenarios", "circle", "--no-progress", "--no-figures"]


@pytest.mark.parametrize(
    ("config", "source", "fix"),
    [
        (None, "the env without a training config", "put the config.yaml of its training beside it"),
        (
            "env: {observe_previous_action: false}\n",
            "the env built from {folder}/config.yaml",
            "replace {folder}/config.yaml with the config.yaml of its training",
        ),
    ],
)
def test_a_model_that_observes_other_entries_than_its_env_is_one_line(config, source, fix, tmp_path, capsys):
    # Before: a traceback from the batch, SB3's "Unexpected observation shape (1, 31) ... please use (37,)".
    folder = tmp_path / "moved"
    folder.mkdir()
    shutil.copy(POLICIES_DIR / "sac_torque" / "model.zip", folder / "m.zip")  # observes 37 entries
    if config is not None:
        (folder / "config.yaml").write_text(config)
    out = tmp_path / "out"
    code, _, err = run(["--policy", str(folder / "m.zip"), *QUICK, "--out", str(out)], capsys)
    assert code == 2
    shown = shown_path(folder)  # as the message shows the files: relative to the current folder
    source, fix = source.format(folder=shown), fix.format(folder=shown)
    observes = f"the model observes 37 entries, {source} gives 31 entries"
    assert err == f"puma-eval: error: moved ({shown}/m.zip): {observes}: {fix}\n"
    assert not out.exists()


def test_a_junk_vecnormalize_file_beside_a_good_model_is_named(tmp_path, capsys):
    folder = tmp_path / "policy"
    shutil.copytree(POLICIES_DIR / "sac_torque", folder, ignore=shutil.ignore_patterns("seeds", "*.png", "*.csv"))
    (folder / "vecnormalize.pkl").write_bytes(b"not a pickle")
    out = tmp_path / "out"
    code, _, err = run(["--policy", str(folder), *QUICK, "--out", str(out)], capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(
        f"puma-eval: error: policy ({shown_path(folder)}/vecnormalize.pkl): cannot load it as VecNormalize statistics ("
    )
    assert not out.exists()


def test_vecnormalize_statistics_of_another_size_than_the_model_are_named(tmp_path, capsys):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    folder = tmp_path / "policy"
    shutil.copytree(POLICIES_DIR / "sac_torque", folder, ignore=shutil.ignore_patterns("seeds", "*.png", "*.csv"))
    VecNormalize(DummyVecEnv([lambda: gym.make("PumaTrack-v0")])).save(str(folder / "vecnormalize.pkl"))  # 31
    out = tmp_path / "out"
    code, _, err = run(["--policy", str(folder), *QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert err == (
        f"puma-eval: error: policy ({shown_path(folder)}/vecnormalize.pkl): cannot load it as VecNormalize statistics "
        "(ValueError: its statistics normalize observations of shape (31,), the model observes (37,): they are "
        "another run's)\n"
    )
    assert not out.exists()


@pytest.mark.parametrize(("flag", "what"), [("--out", "folder"), ("--video", "file")])
@pytest.mark.parametrize("value", ["", " "])
def test_an_empty_out_or_video_is_refused(flag, what, value, tmp_path, capsys, monkeypatch):
    # Before: Path("") is ".", and --out "" wrote the scorecard into the current folder.
    monkeypatch.chdir(tmp_path)
    ran = []
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: ran.append(1))
    monkeypatch.setattr(evaluate, "check_video_path", lambda path: ".gif")
    code, _, err = run([*QUICK, flag, value], capsys)
    assert code == 2 and not ran
    assert err == f"puma-eval: error: {flag} must be a non-empty {what} name, got {value!r}\n"
    assert list(tmp_path.iterdir()) == []


def test_a_scorecard_set_that_cannot_be_written_leaves_the_old_one(tmp_path, capsys):
    # Before: "cannot write into DIR (Is a directory)", scorecard.json and .csv already replaced.
    out = tmp_path / "earlier"
    (out / "scorecard.md").mkdir(parents=True)  # in the way of the run's scorecard.md
    (out / "scorecard.json").write_text("OLD")
    code, _, err = run([*QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert err == f"puma-eval: error: cannot write {out}/scorecard.md (Is a directory)\n"
    assert sorted(p.name for p in out.iterdir()) == ["scorecard.json", "scorecard.md"]  # no temporary file left
    assert (out / "scorecard.json").read_text() == "OLD"


def test_a_scorecard_file_that_fails_while_staged_leaves_the_set_as_it_was(tmp_path, monkeypatch):
    from train.evaluation import scorecard

    out = tmp_path / "earlier"
    out.mkdir()
    for kind in ("json", "csv", "md"):
        (out / f"scorecard.{kind}").write_text(f"OLD {kind}")
    written = scorecard.atomic_write_text
    calls: list[str] = []

    def third_fails(path, text):
        calls.append(str(path))
        if len(calls) == 3:  # scorecard.md's staged copy: the disk is full
            raise OSError(28, "No space left on device")
        return written(path, text)

    monkeypatch.setattr(scorecard, "atomic_write_text", third_fails)
    with pytest.raises(OSError, match="No space left"):
        scorecard.write_scorecard(out, [])
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        f"scorecard.{k}": f"OLD {k}" for k in ("json", "csv", "md")
    }


@pytest.mark.parametrize("algorithm", ["sac", "ppo", "tqc", "crossq"])
def test_a_model_without_a_config_is_loaded_as_the_algorithm_its_zip_records(algorithm, tmp_path, capsys):
    """A model saved by SB3 itself (no puma-train config beside it) names its policy class in the
    zip: a PPO model is loaded as PPO, not tried as SAC ("'ActorCriticPolicy' object has no
    attribute 'actor'")."""
    import gymnasium as gym

    import puma_env
    from train.algorithms import algorithm_class

    env = gym.make(puma_env.ENV_ID, trajectory="circle")
    extra = {"n_steps": 64, "batch_size": 64} if algorithm == "ppo" else {}
    (tmp_path / "mine").mkdir()
    algorithm_class(algorithm)("MlpPolicy", env, device="cpu", seed=0, **extra).save(tmp_path / "mine" / "model.zip")
    env.close()
    code, out, err = run(
        ["--policy", str(tmp_path / "mine" / "model.zip"), *QUICK, "--out", str(tmp_path / "out")], capsys
    )
    assert (code, err) == (0, "")
    assert f"learned policy mine ({algorithm.upper()}, torque" in out
