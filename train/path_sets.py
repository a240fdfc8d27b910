"""Fixed sets of sampled paths: the test set of ``puma-eval``'s ``unseen_paths``.

A path set is a YAML file with ``seed``, ``count`` and ``paths`` (a list of ``trajectory_from_config``
mappings) drawn by ``puma_env.trajectories.sampler.sample_path`` from ``numpy.random.default_rng(seed)``
on the nominal plant. The files ship the drawn paths themselves, so a set stays the same when the
sampler changes. Their seeds are never a training seed: a training env draws its paths from the env
RNG seeded with ``seed + env index`` (seeds 0-99 in the shipped configs) and its evaluation env
draws its validation paths from the env RNG seeded with ``train.training.seeding.VALIDATION_SEED``
(900002); no training env is seeded with this set's seed or that one, also after a resume
(``training_env_seed``).

    python -m train.path_sets configs/paths/test.yaml --seed 900001 --count 24
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from puma_env.files import atomic_write_text, file_path_problem
from puma_env.resources import configs_dir
from puma_env.trajectories import trajectory_from_config
from puma_env.trajectories.sampler import sample_path
from puma_env.validation import check_whole
from puma_env.yaml_files import read_yaml_file
from train.help_format import command_parser

CONFIG_DIR = configs_dir() / "paths"
TEST_SET = CONFIG_DIR / "test.yaml"


def draw_path_set(seed: int, count: int) -> list[dict[str, Any]]:
    """``count`` feasible path configs from ``default_rng(seed)`` on the nominal plant."""
    check_whole("count", count)
    rng = np.random.default_rng(seed)
    return [sample_path(rng)[1] for _ in range(count)]


def load_path_set(path: str | Path = TEST_SET) -> tuple[dict[str, Any], ...]:
    """The path configs of a path-set file, each checked by ``trajectory_from_config``."""
    path = Path(path)
    data = read_yaml_file(path)  # the project's YAML: its errors name the file, 1e-1 is a number
    paths = data.get("paths") if isinstance(data, Mapping) else None
    if not isinstance(paths, list) or not paths:
        raise ValueError(f"{path}: a path set needs a non-empty list 'paths' of trajectory configs")
    for k, config in enumerate(paths):
        try:
            trajectory_from_config(config)
        except ValueError as error:
            raise ValueError(f"{path}: paths[{k}]: {error}") from None
    return tuple(paths)


def _header(seed: int, count: int, out: Path) -> str:
    return (
        f"# {count} feasible paths drawn by puma_env.trajectories.sampler from default_rng({seed}), a seed\n"
        "# no training uses. Written by:\n"
        f"#   python -m train.path_sets {out.as_posix()} --seed {seed} --count {count}\n"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.path_sets", __doc__)
    parser.add_argument("out", help="YAML file to write")
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--count", type=int, required=True)
    args = parser.parse_args(argv)
    try:
        check_whole("--seed", args.seed, 0)  # what default_rng takes
        check_whole("--count", args.count)
    except ValueError as error:
        parser.error(str(error))
    if (problem := file_path_problem("out", args.out)) is not None:  # before the paths are drawn
        parser.error(problem)
    out = Path(args.out)
    paths = draw_path_set(args.seed, args.count)
    body = yaml.safe_dump({"seed": args.seed, "count": args.count, "paths": paths}, sort_keys=False,
                          default_flow_style=None)  # fmt: skip
    try:  # a failed write leaves no half-written file
        atomic_write_text(out, _header(args.seed, args.count, out) + body)
    except OSError as error:
        parser.error(f"out {out}: cannot write it ({error.strerror or error})")
    print(f"wrote {args.count} paths to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
