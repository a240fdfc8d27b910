"""What a puma-eval command line plays (``cli.run_plan``) and draws (``cli.draws_lab_figures``):
a seed given twice runs once, a --trajectory run draws only its comparison, a --policy model without
stable_baselines3 is refused, and the default controllers that play some of the scenarios stay."""

from __future__ import annotations

import json

import pytest

from train.evaluation import cli as evaluate
from train.evaluation.specs import POLICIES_DIR, discover_policies


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = evaluate.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_a_seed_given_twice_runs_once(tmp_path, capsys):
    argv = ["--controllers", "osc", "--scenarios", "circle", "--seeds", "0", "0", "--no-progress", "--no-figures"]
    code, out, _ = run([*argv, "--json", "--out", str(tmp_path / "out")], capsys)
    assert code == 0 and [(r["controller"], r["seed"]) for r in json.loads(out)] == [("osc", 0)]


@pytest.mark.parametrize(
    ("argv", "lab"),
    [([], True), (["--trajectory", "square"], False), (["--trajectory", "square", "--figures"], True)],
    ids=["default", "trajectory", "trajectory-and-figures"],
)
def test_a_run_restricted_by_trajectory_alone_draws_no_lab_figures(argv, lab):
    assert evaluate.draws_lab_figures(evaluate.build_parser().parse_args(argv)) is lab


def test_a_sac_model_without_stable_baselines3_is_one_line(tmp_path, capsys, monkeypatch):
    ran = []
    monkeypatch.setattr(evaluate, "sb3_available", lambda: False)
    monkeypatch.setattr(evaluate, "evaluate", lambda *args, **kwargs: ran.append(1))
    argv = ["--policy", str(POLICIES_DIR / "sac_torque"), "--scenarios", "circle", "--no-progress", "--no-figures"]
    code, _, err = run([*argv, "--out", str(tmp_path / "out")], capsys)  # the default controllers, and a model
    assert code == 2 and not ran and not (tmp_path / "out").exists()
    assert err.startswith("puma-eval: error: the learned policies ") and "sac_torque" in err
    assert err.endswith(" need stable_baselines3, which is not installed (pip install 'puma-env[rl]')\n")


def test_policy_adds_a_learned_policy_and_sac_is_its_older_name(tmp_path, monkeypatch):
    monkeypatch.setattr(evaluate, "sb3_available", lambda: True)
    ppo, sac = POLICIES_DIR / "ppo_torque", POLICIES_DIR / "sac_torque"
    argv = ["--controllers", "osc", "--policy", str(ppo), "--sac", str(sac), "--scenarios", "circle"]
    specs, _, _, _ = evaluate.run_plan(evaluate.build_parser().parse_args(argv), [])
    assert [(s.name, s.kind, s.algorithm) for s in specs] == [
        ("osc", "analytic", "sac"),
        ("ppo_torque", "learned", "ppo"),
        ("sac_torque", "learned", "sac"),
    ]


def test_the_default_run_keeps_the_controllers_that_play_some_of_its_scenarios(monkeypatch):
    monkeypatch.setattr(evaluate, "sb3_available", lambda: True)
    shipped, _ = discover_policies()
    args = evaluate.build_parser(shipped).parse_args(["--scenarios", "circle", "pumasim"])
    specs, _, _, notes = evaluate.run_plan(args, shipped)
    assert {"mpc", "ppo_torque_tracker"} <= {s.name for s in specs}  # mpc on circle, the tracker's on pumasim
    assert not [note for note in notes if note.startswith("left out")]
