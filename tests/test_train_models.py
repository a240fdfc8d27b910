"""puma-train's models (``train.training.models``): each algorithm's class takes the keyword
arguments the package gives it, and ``VecNormalize`` discounts rewards with the algorithm's gamma.

Models are only built here, on the smoke configs' envs (configs/sac_smoke.yaml, ppo_smoke.yaml),
never trained."""

from __future__ import annotations

import pytest
from train_helpers import ROOT, SMOKE

from train.training.config import load_config

PPO_SMOKE = ROOT / "configs" / "ppo_smoke.yaml"


@pytest.mark.parametrize("algorithm", ["sac", "tqc", "crossq", "ppo"])
def test_each_algorithm_builds_with_the_packages_model_kwargs(algorithm: str) -> None:
    if algorithm in ("tqc", "crossq"):
        pytest.importorskip("sb3_contrib")
    from train.algorithms import algorithm_class
    from train.training.models import model_kwargs
    from train.training.sac import make_vec_env

    config = load_config(PPO_SMOKE if algorithm == "ppo" else SMOKE, [f"algorithm={algorithm}"])
    section = config.ppo if algorithm == "ppo" else config.sac
    env = make_vec_env(config)
    try:
        model = algorithm_class(algorithm)("MlpPolicy", env, seed=0, device="cpu", **model_kwargs(config))
        assert (model.gamma, model.batch_size) == (section.gamma, section.batch_size)
    finally:
        env.close()


@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_vecnormalize_discounts_rewards_with_the_algorithms_gamma(algorithm: str) -> None:
    from train.training.models import normalized
    from train.training.sac import make_vec_env

    overrides = [f"algorithm={algorithm}", "sac.gamma=0.9", "ppo.gamma=0.8", "normalize.reward=true"]
    config = load_config(PPO_SMOKE, overrides)
    env = normalized(make_vec_env(config), config)
    try:
        assert env.gamma == (0.8 if algorithm == "ppo" else 0.9)
    finally:
        env.close()
