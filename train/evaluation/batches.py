"""Every episode of a ``puma-eval`` run, in as few batches as its controllers allow, on two cores:
``evaluate``.

The batches are those of ``train.evaluation.episodes.batch_jobs``, each played by ``play``. With two
cores or more a forked worker loads the learned policies and plays their batches while this process
plays the analytic, MPC and user controllers' (``play_jobs``): torch is imported and the policies
loaded in the worker only, so the run does not wait for them before its first step.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from types import MappingProxyType
from typing import Any

from puma_env.batch import machine_cores
from train.evaluation.episodes import Run, batch_jobs, play, scenario_runs
from train.evaluation.progress import Progress
from train.evaluation.scenarios import Scenario
from train.evaluation.scorecard import EpisodeLog, episode_record, path_set_record
from train.evaluation.specs import ControllerSpec, load_policy

Job = tuple[list[ControllerSpec], list[int]]  # the controllers of one batch, the indices of its runs
Batch = tuple[list[ControllerSpec], list[Run]]  # the controllers of one batch and its runs


class WorkerLost(RuntimeError):
    """The forked worker ended without its results: killed (by the system for lack of memory, or by
    a signal) or crashed."""


def lost(what: str) -> WorkerLost:
    """The error for a worker that was doing ``what`` and ended abruptly."""
    return WorkerLost(f"the second process, which {what}, ended abruptly (killed, e.g. for lack of memory, or crashed)")


def load_policies(specs: Sequence[ControllerSpec]) -> dict[str, Any]:
    """The loaded model of every learned policy of ``specs`` by name (``load_policy``); UsageError
    for one that does not load. Torch's thread count is left as it is (``one_torch_thread``)."""
    learned = {spec.name: spec for spec in specs if spec.kind == "learned"}  # a policy of two batches: loaded once
    return {name: load_policy(spec) for name, spec in learned.items()}


@contextlib.contextmanager
def one_torch_thread(needed: bool = True) -> Iterator[None]:
    """Torch on one thread in the block (a small MLP per step: more threads only add overhead), on
    the caller's count again after; ``needed`` False: nothing (torch is not even imported)."""
    if not needed:
        yield
        return
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def core_halves() -> tuple[set[int], set[int]] | None:
    """This process's cores (its affinity mask) cut in two halves, one per process of
    ``play_jobs``; None where the platform sets no affinity or the mask has one core."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cores = sorted(os.sched_getaffinity(0))
    mine = (len(cores) + 1) // 2  # an odd one here: the analytic batch is the most physics
    return None if len(cores) < 2 else (set(cores[:mine]), set(cores[mine:]))


def pin(cores: set[int]) -> bool:
    """This process on ``cores`` alone; False (and as it was) where the system refuses it (e.g. a
    container's cpuset that changed under the run): the run then goes on unpinned, only slower."""
    try:
        os.sched_setaffinity(0, cores)
    except OSError:
        return False
    return True


@contextlib.contextmanager
def on_cores(cores: set[int] | None) -> Iterator[None]:
    """This process on ``cores`` alone (None: as it is), on its own mask again after (``pin``)."""
    if cores is None:
        yield
        return
    mask = os.sched_getaffinity(0)
    pinned = pin(cores)
    try:
        yield
    finally:
        if pinned:
            pin(mask)


def _start_worker(start: Callable[..., None] | None, args: tuple[Any, ...]) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if start is not None:
        start(*args)


@contextlib.contextmanager
def forked_worker(start: Callable[..., None] | None = None, *args: Any) -> Iterator[ProcessPoolExecutor]:
    """One forked worker process that ignores Ctrl-C (a worker of its own would print a traceback of
    its wait for work) and first runs ``start(*args)`` (the fork hands ``args`` over as they are, not
    pickled): this process gets the KeyboardInterrupt, and when the block raises (Ctrl-C, an error)
    the worker is ended at once, its work not waited for."""
    pool = ProcessPoolExecutor(
        max_workers=1,
        mp_context=multiprocessing.get_context("fork"),
        initializer=_start_worker,
        initargs=(start, args),
    )
    try:
        yield pool
    except BaseException:
        for worker in list((getattr(pool, "_processes", None) or {}).values()):
            worker.terminate()
        pool.shutdown(cancel_futures=True)
        raise
    pool.shutdown()


class _Worker:
    """What the forked worker of ``play_jobs`` plays: its batches, handed over by the fork when it
    starts (``start``), and the policies it loads (``load``). Set in the worker process only."""

    batches: Sequence[Batch] = ()
    models: Mapping[str, Any] = MappingProxyType({})

    @classmethod
    def start(cls, batches: Sequence[Batch], cores: set[int] | None) -> None:
        if cores is not None:  # the worker's half for good: the worker ends with the run
            pin(cores)
        cls.batches = batches

    @classmethod
    def load(cls) -> None:
        import torch

        torch.set_num_threads(1)  # the worker's own process, for good (``one_torch_thread``)
        cls.models = load_policies([group[0] for group, _ in cls.batches])

    @classmethod
    def play_batch(cls, k: int) -> dict[str, list[EpisodeLog]]:
        group, runs = cls.batches[k]
        return play(group, runs, cls.models.get(group[0].name))


def _raise_failed(futures: Sequence[Future]) -> None:
    """The error of the first of ``futures`` that failed, raised here."""
    for future in futures:
        if future.done() and (error := future.exception()) is not None:
            raise error


def process_split(groups: Sequence[Sequence[ControllerSpec]]) -> tuple[list[int], list[int]]:
    """The indices of the batches (each given by its controllers, ``batch_jobs``' order) that this
    process plays and those the worker plays, in ``play_jobs`` with two cores: the learned policies'
    go to the worker (they come last), the others stay here; with only learned ones, the first stays."""
    here = [k for k, group in enumerate(groups) if group[0].kind != "learned"] or [0]
    return here, [k for k in range(len(groups)) if k not in here]


def play_jobs(jobs: Sequence[Job], runs: Sequence[tuple[int, int | None, Run]], progress: Progress) -> list[dict]:
    """Every job's logs (``play``), in order. With two cores or more a forked worker loads the
    learned policies and plays their batches while this process plays the others (the analytic,
    MPC and user controllers; the first batch when all are learned), so the one's Python and torch
    run while the other's physics does; the logs are the same. The worker's error (a policy that
    does not load) is raised here at the next step, not after this process's batches. Each process
    runs on its half of the cores (``core_halves``), its rollouts with as many threads: with the
    machine's count each, the two processes' rollout threads would take turns on the cores and each
    rollout wait for its slowest thread."""
    batches = [(group, [runs[i][2] for i in indices]) for group, indices in jobs]
    local, away = process_split([group for group, _ in batches])

    def here(k: int, models: Mapping[str, Any]) -> dict[str, list[EpisodeLog]]:
        group, batch_runs = batches[k]
        names = ", ".join(spec.name for spec in group)
        n = len(batch_runs) * len(group)
        progress.task(f"batch {k + 1}/{len(batches)} ({names}): {n} episode{'' if n == 1 else 's'}")
        return play(group, batch_runs, models.get(group[0].name), progress)

    forks = "fork" in multiprocessing.get_all_start_methods()
    if not away or machine_cores() < 2 or not forks:
        with one_torch_thread(any(group[0].kind == "learned" for group, _ in batches)):
            models = load_policies([group[0] for group, _ in batches])  # each error before any episode
            return [here(k, models) for k in range(len(batches))]
    halves = core_halves()
    mine, theirs = (None, None) if halves is None else halves
    # A Ctrl-C or a user's controller that broke: the worker's batches end now. The fork hands the
    # worker its batches: the specs need no pickling.
    with forked_worker(_Worker.start, [batches[k] for k in away], theirs) as pool:
        try:
            futures = [pool.submit(_Worker.load), *(pool.submit(_Worker.play_batch, j) for j in range(len(away)))]
            progress.watch(lambda: _raise_failed(futures))
            with on_cores(mine), one_torch_thread(any(batches[k][0][0].kind == "learned" for k in local)):
                models = load_policies([group[0] for group, _ in (batches[k] for k in local)])
                logs = {k: here(k, models) for k in local}
            progress.watch(None)
            which = f"batch {away[0] + 1}/{len(batches)}" if len(away) == 1 else f"batches {away[0] + 1}-{away[-1] + 1}"
            forked = ", ".join(spec.name for k in away for spec in batches[k][0])
            progress.task(f"{which} ({forked}, in a second process)", len(away), "batch")
            futures[0].result()
            for k, future in zip(away, futures[1:], strict=True):
                logs[k] = future.result()
                progress.update()
        except BrokenProcessPool:
            raise lost("plays the learned policies' batches") from None
        finally:
            progress.watch(None)
    return [logs[k] for k in range(len(batches))]


def evaluate(
    specs: Sequence[ControllerSpec],
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    progress: bool | Progress = True,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, int], EpisodeLog]]:
    """Every (controller, scenario, seed) episode in as few batches as the controllers allow
    (``controller_groups``; and one per group of scenarios whose shared env arguments differ, when
    they do): the scorecard records, in the order controller, scenario, seed, and the logs (a path
    set's: its first path's, the same path for every controller)."""
    runs = scenario_runs(scenarios, seeds)
    played: dict[str, list[EpisodeLog | None]] = {spec.name: [None] * len(runs) for spec in specs}
    jobs = batch_jobs(specs, [r for _, _, r in runs])
    bar = progress if isinstance(progress, Progress) else Progress(enabled=progress)
    with contextlib.nullcontext() if isinstance(progress, Progress) else bar:
        for (_, indices), logs_of in zip(jobs, play_jobs(jobs, runs, bar), strict=True):
            for name, batch_logs in logs_of.items():
                for i, log in zip(indices, batch_logs, strict=True):
                    played[name][i] = log
    records, logs = [], {}
    for spec in specs:
        by_scenario: dict[tuple[int, int], list[EpisodeLog]] = {}
        for (k, _, run), log in zip(runs, played[spec.name], strict=True):
            if log is not None:  # None: a scenario this controller does not play
                by_scenario.setdefault((k, run.seed), []).append(log)
        for (k, seed), episodes in by_scenario.items():
            scenario = scenarios[k]
            if scenario.path_set is not None:  # one row per path set; its first path's log kept, the
                record = path_set_record([episode_record(log) for log in episodes])  # same for all
                log = episodes[0]
            else:
                (log,) = episodes
                record = episode_record(log)
            logs[(spec.name, scenario.name, seed)] = log
            records.append(record)
    return records, logs
