"""The seeds a run takes, 0 to ``MAX_SEED``: ``check_seed`` checks a config's seed, and
``puma-train --seeds`` states ``seed_rule`` of its list."""

from __future__ import annotations

from puma_env.validation import number_rule, whole_rule
from train.training.typed_data import fail

MAX_SEED = 2**32 - 1  # NumPy's legacy seeding (np.random.seed, which SB3 calls) takes no larger seed
TEST_SET_SEED = 900_001  # the generator of configs/paths/test.yaml, puma-eval's unseen_paths
VALIDATION_SEED = 900_002  # the validation paths' env: the evaluations during training
# No training env may draw its paths from these: it would train on the validation or the test paths.
RESERVED_SEEDS: tuple[int, ...] = (TEST_SET_SEED, VALIDATION_SEED)


def training_env_seed(seed: int, n_envs: int) -> int:
    """The seed of a run's first training env (env i gets it + i, as SB3 seeds a VecEnv): ``seed``
    (mod 2**32), moved past ``RESERVED_SEEDS`` where the run's ``n_envs`` seeds would include one
    (a resume reseeds with seed + steps, which reaches them: 900001 at step 900000 of seed 1)."""
    base = seed % (MAX_SEED + 1)
    while hit := [r for r in RESERVED_SEEDS if base <= r < base + n_envs]:
        base = max(hit) + 1
    return base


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
