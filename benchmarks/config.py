"""How long each benchmark runs: the full run and the test suite's quick run."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from puma_env.validation import check_whole, whole_rule


@dataclass(frozen=True)
class BenchConfig:
    """Sizes of the timed blocks. A rate is the median over ``repeats`` blocks of ``*_steps`` steps,
    measured after ``warmup_steps`` untimed steps."""

    repeats: int = 11
    warmup_steps: int = 2000
    ceiling_steps: int = 20000  # physics steps per block (single mj_step calls)
    env_steps: int = 4000  # env steps per block (PumaTrack-v0 and Reacher-v5 alike)
    closed_loop_episodes: int = 3  # full 20 s `nominal` episodes per controller
    vector_steps: int = 300  # vector steps per block (each steps batch_num_envs envs)
    vector_repeats: int = 7
    batch_num_envs: int = 64  # the vector env's N (and EnvPool's)
    closed_loop_num_envs: int = 64  # seeds of C4 in the batched OSC closed loop
    sac_total_steps: int = 1500
    sac_learning_starts: int = 500
    sac_rounds: int = 7  # paired rounds of one SAC run per env, the order rotating
    rollout_steps: int = 100_000  # the peak-RSS rollout
    soak_steps: int = 1_000_000  # the RSS-drift soak
    soak_samples: int = 11  # RSS readings spread over the soak (the first after the warm-up)
    memory_small_num_envs: int = 1000  # the two vector envs whose RSS gives the bytes an env takes
    memory_large_num_envs: int = 4000
    eval_repeats: int = 3  # runs of each puma-eval command (the median is the figure)
    seed: int = 0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            minimum = 0 if f.name in ("warmup_steps", "seed") else 1
            check_whole(f.name, value, minimum)
        if self.sac_learning_starts >= self.sac_total_steps:
            raise ValueError(
                f"sac_learning_starts must be below sac_total_steps ({self.sac_total_steps}), "
                f"got {self.sac_learning_starts}"
            )
        if self.memory_large_num_envs <= self.memory_small_num_envs:
            raise ValueError(
                f"memory_large_num_envs must be above memory_small_num_envs ({self.memory_small_num_envs}), "
                f"got {self.memory_large_num_envs}"
            )
        if self.soak_samples < 2:
            raise ValueError(f"soak_samples must be {whole_rule(2)} (start and end), got {self.soak_samples}")

    def with_soak_steps(self, steps: int) -> BenchConfig:
        return replace(self, soak_steps=steps)


FULL = BenchConfig()
QUICK = BenchConfig(
    repeats=3,
    warmup_steps=100,
    ceiling_steps=2000,
    env_steps=300,
    closed_loop_episodes=1,
    vector_steps=20,
    vector_repeats=2,
    batch_num_envs=8,
    closed_loop_num_envs=4,
    sac_total_steps=200,
    sac_learning_starts=100,
    sac_rounds=1,
    rollout_steps=2000,
    soak_steps=3000,
    soak_samples=3,
    memory_small_num_envs=50,
    memory_large_num_envs=200,
    eval_repeats=1,
)
