"""One evaluation of ``puma-train``, played one episode after the other on one env and side by
side in one batch (``train.training.validation_env``): the wall time of each and their episodes.

    python -m train.studies.eval_speed [--config configs/ppo_torque.yaml] [--model policies/ppo_torque/model.zip]

Both walk the validation episodes of the config (its ``n_eval_episodes``, the env seeded as
``puma-train`` seeds it) with the model's deterministic policy, as SB3's ``evaluate_policy`` does
during training; printed: each way's seconds, and each episode's length and return both ways
(by length: the batch's episodes end in their own order).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from puma_env.options import is_sampled
from puma_env.resources import configs_dir, policies_dir
from train.algorithms import load_policy
from train.help_format import command_parser
from train.training.config import env_trajectory, load_config
from train.training.sac import EVAL_SEED_OFFSET, VALIDATION_SEED, EnvFactory, _evaluation_env


def timed(env: VecEnv, model: object, episodes: int, seed: int) -> tuple[float, list[float], list[int]]:
    env.seed(seed)
    start = time.perf_counter()
    returns, lengths = evaluate_policy(model, env, n_eval_episodes=episodes, deterministic=True,
                                       return_episode_rewards=True)  # fmt: skip
    return time.perf_counter() - start, list(returns), list(lengths)


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.eval_speed", __doc__)
    parser.add_argument(
        "--config", type=Path, default=configs_dir() / "ppo_torque.yaml", help="default: the shipped ppo_torque.yaml"
    )
    parser.add_argument(
        "--model",
        type=Path,
        default=policies_dir() / "ppo_torque" / "model.zip",
        help="default: the shipped ppo_torque",
    )
    args = parser.parse_args(argv)
    try:
        config = load_config(args.config)
    except ValueError as error:  # a config that is missing or not valid: one line
        parser.error(str(error))
    if not args.model.is_file():
        parser.error(f"--model {args.model}: no such file")
    import torch

    torch.set_num_threads(1)  # as puma-train
    if config.normalize.enabled:
        parser.error(f"{args.config}: a config with normalize is not measured here (the statistics are the run's)")
    model = load_policy(config.algorithm, args.model, None)
    sampled = is_sampled(env_trajectory(config.env.trajectory))
    seed = VALIDATION_SEED if sampled else config.seed + EVAL_SEED_OFFSET
    episodes = config.n_eval_episodes
    one = DummyVecEnv([EnvFactory(config.env)])
    batch = _evaluation_env(config)
    try:
        t_one, r_one, l_one = timed(one, model, episodes, seed)
        t_batch, r_batch, l_batch = timed(batch, model, episodes, seed)
    finally:
        one.close()
        batch.close()
    print(f"{episodes} validation episodes of {args.config}, {args.model}")
    print(f"one env, one episode after the other: {t_one:.2f} s")
    print(f"one batch of {episodes} envs:             {t_batch:.2f} s ({t_one / t_batch:.1f}x)")
    # evaluate_policy lists a batch's episodes as they end: compare them by (length, return).
    print("length (one env)  return (one env)  length (batch)  return (batch)")
    one_way = sorted(zip(l_one, r_one, strict=True))
    batched = sorted(zip(l_batch, r_batch, strict=True))
    for (la, a), (lb, b) in zip(one_way, batched, strict=True):
        print(f"{la:>16}  {a:>16.6f}  {lb:>14}  {b:>14.6f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
