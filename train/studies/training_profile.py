"""Where a training run's time goes: cProfile over the first env steps of a config's run.

    python -m train.studies.training_profile [CONFIG] [--steps 40960] [--top 25]

Builds the run as ``puma-train CONFIG`` does (evaluations and checkpoints off, into a temporary
folder), trains ``--steps`` env steps under cProfile and prints the env steps per second and the
``--top`` functions by cumulative time: e.g. how much goes to the learner (``train``), to stepping
the envs, and to starting episodes (a sampled path's feasibility check at every reset).
"""

from __future__ import annotations

import cProfile
import io
import pstats
import tempfile
import time
from collections.abc import Sequence
from dataclasses import replace

from puma_env.resources import configs_dir
from train.help_format import command_parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.training_profile", __doc__)
    parser.add_argument(
        "config",
        nargs="?",
        default=str(configs_dir() / "ppo_torque.yaml"),
        help="a puma-train config (default: ppo_torque)",
    )
    parser.add_argument("--steps", type=int, default=40960, help="env steps to profile (default 40960)")
    parser.add_argument("--top", type=int, default=25, help="functions to print (default 25)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.top < 1:
        parser.error(f"--steps and --top must be whole numbers >= 1, got {args.steps} and {args.top}")
    from train.training.config import load_config

    never = str(10 * args.steps)  # no evaluation or checkpoint inside the profiled steps
    overrides = [f"total_steps={args.steps}", f"eval_freq={never}", f"checkpoint_freq={never}"]
    try:
        load_config(args.config, overrides)  # a config that is missing or not valid: one line, before torch
    except ValueError as error:
        parser.error(str(error))
    import torch

    from train.training.sac import Trainer

    torch.set_num_threads(1)  # as puma-train
    with tempfile.TemporaryDirectory() as folder:
        config = replace(load_config(args.config, overrides, folder), max_minutes=None)
        trainer = Trainer(config, verbose=0)
        try:
            profile = cProfile.Profile()
            start = time.perf_counter()
            profile.enable()
            trainer.model.learn(total_timesteps=args.steps)
            profile.disable()
            seconds = time.perf_counter() - start
        finally:
            trainer.close()
    print(f"{args.config}: {args.steps} env steps in {seconds:.1f} s ({args.steps / seconds:.0f} steps/s, profiled)")
    text = io.StringIO()
    pstats.Stats(profile, stream=text).sort_stats("cumulative").print_stats(args.top)
    print(text.getvalue())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
