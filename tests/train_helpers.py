"""What the puma-train tests share: the smoke config and a YAML writer."""

from __future__ import annotations

from pathlib import Path

import yaml

from train.training.config import TrainConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "sac_smoke.yaml"  # 1 s episodes, [16, 16] networks, a few hundred steps


def smoke_config(out: Path, *overrides: str) -> TrainConfig:
    return load_config(SMOKE, overrides, out_dir=str(out))


def write_yaml(path: Path, data: object) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path
