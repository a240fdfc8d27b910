"""``puma-train``: train SB3 SAC or PPO (or TQC, CrossQ) on ``PumaTrack-v0`` from a YAML config (also
``python -m train``).

    puma-train configs/sac_torque.yaml [--set sac.learning_rate=1e-4 ...] [--out DIR] [--resume]
    puma-train configs/sac_torque.yaml --seeds 0 1 2 [--jobs 2]   (DIR/seed_0, DIR/seed_1, ...)
    puma-train configs/ppo_torque.yaml --seeds 0 1 2
    puma-train sac_torque ...    (a config shipped with the package, by name: from any folder)

A bad config (unknown key, wrong value, bad ``--set``, a file that is not YAML), an output folder
that already holds a run or one in use by another ``puma-train`` (its ``.lock``) is reported as one
line on stderr with exit status 2, before anything is trained. Ctrl-C saves a checkpoint and
``model.zip``, prints the command that continues the run and exits with status 130; one before
the training begins (while torch loads, say) prints one line and writes nothing. ``--resume``
continues the run in the output folder with its own ``config.yaml`` (the interrupted run's
overrides included), the ``--set`` of the resume command applied on top; the config argument then
only names the folder (its ``out_dir``, unless ``--out`` is given).
"""

from __future__ import annotations

import argparse
import importlib.util
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from puma_env.resources import configs_dir
from puma_env.validation import whole_rule
from train.help_format import WrappedRawFormatter
from train.launch import TRAIN_INTERRUPTED as INTERRUPTED
from train.training.artifacts import EVAL_COLUMNS, RunPaths, resumable_checkpoint
from train.training.buffer_memory import check_buffer_memory
from train.training.config import TrainConfig, dump_config, load_config, reference, resumed_config
from train.training.env_args import check_env
from train.training.out_dir import check_out_dir, make_run_folder
from train.training.seeds import check_seed_folders, run_seeds, seed_runs

RL_INSTALL = "pip install torch==2.13.0 && pip install 'puma-env[rl]' (the rl extra)"
_OUTPUT_FOLDER = (
    "output folder: config.yaml (resolved config), model.zip (the model at the end, also after Ctrl-C), "
    "eval.csv (a row per evaluation; columns: {columns}), learning_curve.png, best/best_model.zip "
    "(best evaluated return), checkpoints/, tb/ (TensorBoard: tensorboard --logdir DIR/tb), vecnormalize.pkl "
    "(with normalize: the VecNormalize statistics of model.zip, likewise in best/ and checkpoints/), .lock "
    "(held while a run uses the folder: a second puma-train on it stops with an error)."
)

_EPILOG = """\
config keys (YAML; nested sections as mappings, --set with dotted paths):
{keys}

{output_folder}

With --seeds, each seed is its own run in DIR/seed_<S> (the files above, plus train.log), at most --jobs at a time.

examples:
  puma-train configs/sac_torque.yaml
  puma-train configs/sac_torque.yaml --seeds 0 1 2
  puma-train configs/ppo_torque.yaml --seeds 0 1 2
  puma-train sac_smoke --set sac.learning_rate=1e-4 --out runs/try
  puma-train configs/sac_torque.yaml --set total_steps=200000 --resume
"""


JOBS = 2  # --seeds' runs at once by default: one per core of a 2-core machine


def epilog() -> str:
    """The help's epilog: every config key, and the output folder with the columns ``eval.csv`` is
    written with (``artifacts.EVAL_COLUMNS``, so the two cannot drift apart)."""
    folder = _OUTPUT_FOLDER.format(columns=", ".join(EVAL_COLUMNS))
    return _EPILOG.format(
        keys="\n".join(f"  {line}" for line in reference()),
        output_folder=folder,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="puma-train",
        description="Train SAC or PPO (stable-baselines3; TQC, CrossQ: sb3-contrib) on PumaTrack-v0 from a YAML "
        "config.",
        epilog=epilog(),
        formatter_class=WrappedRawFormatter,
    )
    parser.add_argument(
        "config",
        help="YAML config file, e.g. configs/sac_torque.yaml, or the name of a shipped one: "
        + ", ".join(shipped_configs()),
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override one config key (repeatable); VALUE is read as YAML, e.g. --set sac.learning_rate=1e-4 "
        "--set sac.policy_kwargs.net_arch=[64,64] --set env.payload_range=null",
    )
    parser.add_argument("--out", metavar="DIR", help="output folder (overrides out_dir of the config)")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in the output folder from its latest checkpoint (and replay buffer, if saved) "
        "up to total_steps, keeping the step count, with the folder's config.yaml (the run's own overrides "
        "included) and this command's --set on top; algorithm, env, sac, ppo, normalize, seed and n_envs must not "
        "change",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="only validate the config (its env built as the run builds it) and the output folder (as the run "
        "checks it: a run it holds, another run's lock), print the config resolved (YAML) and exit "
        "(with --resume: the one it would continue; "
        "with --seeds: each seed's, one YAML document each)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        metavar="S",
        help="train one run per seed, in seed_<S> of the output folder (overrides seed)",
    )
    parser.add_argument("--jobs", type=int, help=f"with --seeds: runs at once (default {JOBS}, one per core)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no lines per evaluation on stdout")
    return parser


def shipped_configs() -> list[str]:
    """The training configs shipped with the package (``configs/sac_*.yaml``, ``configs/ppo_*.yaml``), by name."""
    return sorted(p.stem for pattern in ("sac_*.yaml", "ppo_*.yaml") for p in configs_dir().glob(pattern))


def config_path(arg: str) -> Path:
    """``arg`` as a file when it is one, else the shipped config of that name (when there is one):
    ``sac_torque``, or the repository's path ``configs/sac_torque.yaml`` from a folder without it, as
    ``puma-eval --trajectory configs/...`` reads a shipped file (saying so, on stderr)."""
    path = Path(arg)
    shipped = configs_dir() / path.name
    if not path.exists() and path.parts == ("configs", path.name) and shipped.is_file():
        print(f"puma-train: no {path} here; the shipped one: {shipped}", file=sys.stderr)
        return shipped
    if not path.exists() and path.suffix in (".yaml", ".yml") and path.stem in shipped_configs():
        raise ValueError(
            f"{path}: no such file (here, in {str(Path.cwd())!r}); the package ships a config of that name: "
            f"pass {path.stem!r} instead of the path to train it from any folder"
        )
    if path.exists() or path.suffix:
        return path
    if arg in shipped_configs():
        return configs_dir() / f"{arg}.yaml"
    raise ValueError(f"config {arg!r} is neither a file nor a shipped config ({', '.join(shipped_configs())})")


def _naming_the_folder(overrides: Sequence[str]) -> list[str]:
    """The overrides that name a run's folder: all a resume takes from the command's file."""
    return [o for o in overrides if o.startswith("out_dir=")]


def _command_config(args: argparse.Namespace, overrides: Sequence[str], out: str | None, resume: bool) -> TrainConfig:
    """The config a run in ``out`` trains: the command's file with ``overrides``, or with ``resume``
    and a ``config.yaml`` in the folder that run's own (``resumed_config``). The command's file then
    only names the folder: the overrides are checked against the run's config, whose rollout, say,
    may differ from the file's."""
    path = config_path(args.config)
    if resume:
        named = load_config(path, _naming_the_folder(overrides), out)
        if RunPaths(Path(named.out_dir)).config.is_file():
            return resumed_config(named, overrides)
    return load_config(path, overrides, out)


def _seed_configs(args: argparse.Namespace, config: TrainConfig) -> list[TrainConfig]:
    """The config each seed of ``--seeds`` trains, resolved as its own run resolves it."""
    return [
        _command_config(args, [*args.overrides, f"seed={run.seed}"], str(run.out_dir), args.resume)
        for run in seed_runs(config.out_dir, args.seeds)
    ]


def _check_evaluates(config: TrainConfig) -> None:
    """``ValueError`` for a fresh run that would never evaluate (``eval_freq`` above ``total_steps``):
    it would write no ``eval.csv`` or ``best/``, which a run is for. A resume is not checked: its run
    has evaluated already, and its next evaluation may lie past the raised ``total_steps`` either way.
    ``TrainConfig`` itself takes such an ``eval_freq``: a profile of the training alone
    (``train.studies.training_profile``) leaves the evaluations out that way."""
    if config.eval_freq > config.total_steps:
        raise ValueError(
            f"eval_freq must be at most total_steps = {config.total_steps} (a run that never evaluates writes no "
            f"eval.csv or best/best_model.zip), got {config.eval_freq}"
        )


def _fail(error: Exception) -> NoReturn:
    message = " ".join(str(error).split())  # one line, whatever the message held
    print(f"puma-train: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns 0 when done, 130 when interrupted; exits 2 on a bad config."""
    args = build_parser().parse_args(argv)
    if args.jobs is not None and args.seeds is None:
        _fail(ValueError(f"--jobs {args.jobs} needs --seeds: it is how many seeds train at once"))
    args.jobs = JOBS if args.jobs is None else args.jobs
    folder = args.out  # the output folder, once known
    try:
        try:
            if args.seeds is not None and args.resume:  # each seed's folder holds its own config.yaml
                config = load_config(config_path(args.config), _naming_the_folder(args.overrides), args.out)
            else:
                config = _command_config(args, args.overrides, args.out, args.resume)
            folder = config.out_dir
            if args.resume and args.seeds is None:  # --check too: is there a run to continue, to total_steps?
                resumable_checkpoint(RunPaths(Path(config.out_dir)), config.total_steps)
            checked = _seed_configs(args, config) if args.seeds is not None else [config]  # every seed's, checked
            for each in checked:  # the env as the run builds it: --check refuses what the run would
                check_buffer_memory(each, *check_env(each))  # torch and SB3 not loaded: the buffers' sizes
                if not args.resume:
                    _check_evaluates(each)
            if args.seeds is not None:  # and the output folder as the run checks it, writing nothing
                runs = seed_runs(config.out_dir, args.seeds)
                if args.jobs < 1:
                    raise ValueError(f"--jobs must be {whole_rule(1)}, got {args.jobs}")
                fresh = check_seed_folders(runs, args.resume)
                for run, each in zip(runs, checked, strict=True):  # a seed it continues, to its total_steps
                    if args.resume and run not in fresh:
                        resumable_checkpoint(RunPaths(run.out_dir), each.total_steps)
            else:
                check_out_dir(RunPaths(Path(config.out_dir)), args.resume)
        except ValueError as error:
            _fail(error)
        if args.check:
            print("---\n".join(dump_config(c) for c in checked), end="")
            return 0
        missing = [name for name in ("torch", "stable_baselines3") if importlib.util.find_spec(name) is None]
        if missing:  # the config is checked without them (--check); the training needs them
            _fail(ValueError(f"training needs {' and '.join(missing)}, not installed: {RL_INSTALL}"))
        if args.seeds is not None:
            try:
                for run in runs:
                    make_run_folder(RunPaths(run.out_dir))
            except ValueError as error:
                _fail(error)
        else:
            from train.training.sac import Trainer  # torch and SB3 load only once the config is valid

            try:
                trainer = Trainer(config, resume=args.resume, verbose=0 if args.quiet else 1)
            except ValueError as error:
                _fail(error)
    except KeyboardInterrupt:  # Ctrl-C while the config is checked, torch loads or the model is built: nothing to save
        where = f" in {folder}" if folder is not None else ""
        print(f"{INTERRUPTED}{where}", file=sys.stderr)
        return 130
    if args.seeds is not None:
        return run_seeds(args.config, runs, args.overrides, args.resume, args.jobs, fresh)
    from train.training.sac import TrainingDiverged

    try:
        result = trainer.run()
    except TrainingDiverged as error:
        print(f"puma-train: error: {error}", file=sys.stderr)
        return 1
    finally:
        trainer.close()
    state = "interrupted" if result.interrupted else "done"
    if result.time_limited:
        state += f" (max_minutes = {config.max_minutes:g} reached)"
    print(
        f"puma-train: {state} at {result.num_timesteps} steps ({result.steps_trained} in this run, "
        f"{result.steps_per_second:.0f} steps/s)\npuma-train: output in {result.out_dir}",
        flush=True,
    )
    if args.resume and result.steps_trained == 0 and not (result.interrupted or result.time_limited):
        # The run had already reached its total_steps: say how to train on rather than only "0".
        more = shlex.join(["puma-train", args.config, "--out", str(result.out_dir), "--resume", "--set",
                           f"total_steps={2 * result.num_timesteps}"])  # fmt: skip
        print(f"puma-train: the run had reached its total_steps already; to train on, raise it: {more}", flush=True)
    if result.interrupted:
        # The folder's config.yaml holds this run's overrides: the resume needs none of them.
        resume = shlex.join(["puma-train", args.config, "--out", str(result.out_dir), "--resume"])
        print(f"puma-train: continue with: {resume}", flush=True)
        return 130
    return 0
