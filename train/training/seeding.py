"""The seeds a run takes, 0 to ``MAX_SEED``: ``check_seed`` checks a config's seed, and
``puma-train --seeds`` states ``seed_rule`` of its list."""

from __future__ import annotations

from puma_env.validation import number_rule, whole_rule
from train.training.typed_data import fail

MAX_SEED = 2**32 - 1  # NumPy's legacy seeding (np.random.seed, which SB3 calls) takes no larger seed


def seed_rule(seed: int) -> str | None:
    """What ``seed`` fails to be (``a whole number >= 0``, ``... <= MAX_SEED``), or None when
    0 <= seed <= ``MAX_SEED``."""
    if seed < 0:
        return whole_rule(0) if isinstance(seed, int) else number_rule(0)
    return f"a whole number <= {MAX_SEED} (NumPy's largest seed)" if seed > MAX_SEED else None


def check_seed(name: str, seed: int) -> None:
    """``ValueError`` unless 0 <= ``seed`` <= ``MAX_SEED`` (``seed_rule``)."""
    rule = seed_rule(seed)
    if rule is not None:
        fail(name, rule, seed)
