"""Timed blocks: each benchmark figure is a median over repeated blocks, and figures that are
compared are measured in interleaved rounds so that a load change hits both alike."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Mapping, Sequence

import mujoco
import numpy as np

from puma_env.batch import PlantBatch

Block = Callable[[], float]  # runs one block, returns the seconds it timed (setup excluded)


def interleaved(blocks: Mapping[str, Block], repeats: int) -> dict[str, list[float]]:
    """Run every block once per round for ``repeats`` rounds; the order rotates from round to round
    so that no block always runs first. Returns the timed seconds per block name, one per round."""
    names = list(blocks)
    seconds: dict[str, list[float]] = {name: [] for name in names}
    for r in range(repeats):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            seconds[name].append(blocks[name]())
    return seconds


def median_rate(count: int, seconds: Sequence[float]) -> float:
    """Items per second of the median block."""
    return count / statistics.median(seconds)


def median_ratio(numerator: Sequence[float], denominator: Sequence[float]) -> float:
    """The median over rounds of numerator[i] / denominator[i] (e.g. two blocks' times)."""
    return statistics.median(a / b for a, b in zip(numerator, denominator, strict=True))


def timed(fn: Callable[[], object]) -> float:
    """Seconds one call of ``fn`` takes."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def random_actions(space_low: np.ndarray, space_high: np.ndarray, count: int, seed: int) -> np.ndarray:
    """``count`` uniform actions drawn up front (float32, as a Box space samples), so that the timed
    loop does not time the random number generator."""
    rng = np.random.default_rng(seed)
    low, high = np.asarray(space_low, dtype=np.float64), np.asarray(space_high, dtype=np.float64)
    return rng.uniform(low, high, (count, *low.shape)).astype(np.float32)


class PhysicsState:
    """A full integration state of an ``MjData`` (time, qpos, qvel, act, warm start, ctrl, ...),
    to restart the physics from exactly the same point."""

    SPEC = mujoco.mjtState.mjSTATE_INTEGRATION

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.state = np.empty(mujoco.mj_stateSize(model, self.SPEC))
        mujoco.mj_getState(model, data, self.state, self.SPEC)

    def restore(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        mujoco.mj_setState(model, data, self.state, self.SPEC)


class PlantReplay:
    """An env block with its physics taken out: one run of ``block`` records the states each
    ``PlantBatch.step`` of ``plants`` reached; from then on that step hands back the recorded states
    and instability masks in order, so the env around it does all its own work and MuJoCo none.
    Calling the replay runs ``block`` again (it must reset with its seed: the same steps each time)
    and says in ``exact`` whether every run ended where the recorded one did.

    ``pause`` [s], when > 0: each replayed step first sleeps that long, as the env waits for the
    physics threads, but with no physics run; ``pauses`` keeps the seconds slept per call, so the
    call's time minus its pauses is the env's Python after each such wait."""

    def __init__(self, plants: PlantBatch, block: Block, pause: float = 0.0) -> None:
        if not pause >= 0.0:
            raise ValueError(f"pause must be >= 0 seconds, got {pause!r}")
        self.pause = pause
        self.pauses: list[float] = []
        self._paused = 0.0
        self._plants, self._block = plants, block
        self._states: list[np.ndarray] = []
        self._unstable: list[np.ndarray] = []
        physics = plants.step

        def record(ctrl: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
            unstable = physics(ctrl, active=active)
            self._states.append(plants.state.copy())
            self._unstable.append(unstable.copy())
            return unstable

        plants.step = record  # type: ignore[method-assign]
        block()
        self._final = plants.state.copy()
        plants.step = self._replay  # type: ignore[method-assign]
        self._next = 0
        self.exact = True

    def _replay(self, ctrl: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """What ``PlantBatch.step`` leaves, without the physics: the next recorded states (one
        state copy, as the real step makes), after the ``pause``; the recorded pass had the same
        ``active`` envs."""
        if self.pause > 0.0:
            start = time.perf_counter()
            time.sleep(self.pause)
            self._paused += time.perf_counter() - start
        k = self._next
        self._plants.state[:] = self._states[k]
        self._next = k + 1
        return self._unstable[k].copy()

    def __call__(self) -> float:
        self._next, self._paused = 0, 0.0
        seconds = self._block()
        self.pauses.append(self._paused)
        self.exact = self.exact and self._next == len(self._states)
        self.exact = self.exact and bool(np.array_equal(self._plants.state, self._final))
        return seconds


class RolloutClock:
    """Sums the wall time of every ``mujoco.rollout`` call a ``PlantBatch`` makes (``seconds``): the
    physics as the env runs it, between its own Python. Two clock reads per call, a few tenths of
    a microsecond against a batch step of milliseconds."""

    def __init__(self, plants: PlantBatch) -> None:
        self.seconds = 0.0
        pool = plants._pool  # the batch's persistent rollout pool
        rollout = pool.rollout

        def clocked(*args: object, **kwargs: object) -> object:
            start = time.perf_counter()
            try:
                return rollout(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start

        pool.rollout = clocked  # type: ignore[method-assign]
