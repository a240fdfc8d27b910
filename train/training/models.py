"""The SB3 model of a ``TrainConfig``: its constructor arguments, its optional ``VecNormalize``.

``model_kwargs(config)`` gives the keyword arguments of ``SAC`` (and TQC, CrossQ: the ``sac``
section) or ``PPO`` (the ``ppo`` section) besides the policy, env and seed; ``normalized(venv, ...)``
wraps an env in ``VecNormalize`` as the ``normalize`` section asks, fresh or with saved statistics.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import torch
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from torch import nn

from train.training.config import LearningRateSchedule, PolicyConfig, PPOConfig, SACConfig, TrainConfig

ACTIVATION_FUNCTIONS: Mapping[str, type[nn.Module]] = MappingProxyType(
    {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU, "gelu": nn.GELU, "silu": nn.SiLU}
)


def learning_rate(rate: float, schedule: LearningRateSchedule) -> Any:
    """A constant rate, or SB3's ``LinearSchedule`` from ``rate`` down to 0 at the end of the run."""
    return rate if schedule == "constant" else LinearSchedule(rate, 0.0, 1.0)


def policy_kwargs(policy: PolicyConfig) -> dict[str, Any]:
    return {"net_arch": list(policy.net_arch), "activation_fn": ACTIVATION_FUNCTIONS[policy.activation]}


def sac_kwargs(sac: SACConfig, algorithm: str = "sac") -> dict[str, Any]:
    """``SAC(...)`` (or TQC, CrossQ) keyword arguments of the hyperparameters."""
    kwargs = {
        "learning_rate": learning_rate(sac.learning_rate, sac.learning_rate_schedule),
        "buffer_size": sac.buffer_size,
        "learning_starts": sac.learning_starts,
        "batch_size": sac.batch_size,
        "tau": sac.tau,
        "gamma": sac.gamma,
        "train_freq": sac.train_freq,
        "gradient_steps": sac.gradient_steps,
        "ent_coef": sac.ent_coef,
        "target_entropy": sac.target_entropy,
        "policy_kwargs": policy_kwargs(sac.policy_kwargs),
    }
    if algorithm == "crossq":
        del kwargs["tau"]  # no target network
    return kwargs


def ppo_kwargs(ppo: PPOConfig) -> dict[str, Any]:
    """``PPO(...)`` keyword arguments of the hyperparameters (separate actor and critic networks of
    ``net_arch`` each, SB3's default for a list)."""
    return {
        "learning_rate": learning_rate(ppo.learning_rate, ppo.learning_rate_schedule),
        "n_steps": ppo.n_steps,
        "batch_size": ppo.batch_size,
        "n_epochs": ppo.n_epochs,
        "gamma": ppo.gamma,
        "gae_lambda": ppo.gae_lambda,
        "clip_range": ppo.clip_range,
        "ent_coef": ppo.ent_coef,
        "vf_coef": ppo.vf_coef,
        "max_grad_norm": ppo.max_grad_norm,
        "target_kl": ppo.target_kl,
        "policy_kwargs": {**policy_kwargs(ppo.policy_kwargs), "log_std_init": ppo.log_std_init},
    }


def model_kwargs(config: TrainConfig) -> dict[str, Any]:
    """The algorithm's keyword arguments from its section of ``config``."""
    if config.algorithm == "ppo":
        return ppo_kwargs(config.ppo)
    return sac_kwargs(config.sac, config.algorithm)


def policy_config(config: TrainConfig) -> PolicyConfig:
    return config.ppo.policy_kwargs if config.algorithm == "ppo" else config.sac.policy_kwargs


def gamma(config: TrainConfig) -> float:
    return config.ppo.gamma if config.algorithm == "ppo" else config.sac.gamma


def zero_action_mean(model: Any) -> None:
    """Set the actor's mean layer to zero: the deterministic action is 0 until training moves it."""
    mean = model.actor.mu if hasattr(model, "actor") else model.policy.action_net
    with torch.no_grad():
        mean.weight.zero_()
        mean.bias.zero_()


def normalized(venv: VecEnv, config: TrainConfig, stats: Path | None = None, training: bool = True) -> VecEnv:
    """``venv`` in ``VecNormalize`` when ``config.normalize`` asks for it (else ``venv`` itself):
    the statistics of ``stats`` when given (a resumed run), else fresh ones. ``training=False``: an
    evaluation env, whose statistics the evaluation callback copies from the training env and whose
    rewards stay raw."""
    norm = config.normalize
    if not norm.enabled:
        return venv
    if stats is not None:
        wrapped = VecNormalize.load(str(stats), venv)
        wrapped.training = training
        return wrapped
    return VecNormalize(
        venv,
        training=training,
        norm_obs=norm.observation,
        norm_reward=norm.reward and training,
        clip_obs=norm.clip_observation,
        clip_reward=norm.clip_reward,
        gamma=gamma(config),
    )
