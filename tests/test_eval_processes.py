"""Which process plays which batch of a ``puma-eval`` run (``train.evaluation.batches.play_jobs``):
the learned policies in a forked worker that loads them, the rest here; a worker's error and a
Ctrl-C end both at once."""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from train.evaluation import batches, episodes
from train.evaluation.progress import Progress
from train.evaluation.scenarios import SCENARIOS
from train.evaluation.specs import ControllerSpec, UsageError

MASK = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None  # this process's, at import
NEEDS_TWO_CORES = pytest.mark.skipif(
    MASK is None or len(MASK) < 2, reason="one core, or a platform without an affinity mask"
)


def gone(pid: int) -> bool:
    """Whether the process ``pid`` has ended: none such, or a zombie (ended, not yet reaped)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return True
    return stat.rpartition(")")[2].split()[0] == "Z"


def started(pid_file: Path) -> int:
    """The pid a worker wrote into ``pid_file`` as it started, once it has (a minute at most)."""
    for _ in range(6000):
        if pid_file.is_file() and (text := pid_file.read_text()).endswith("\n"):
            return int(text)
        time.sleep(0.01)
    pytest.fail(f"no worker started: no pid in {pid_file}")


@contextlib.contextmanager
def ended_afterwards(pid_file: Path) -> Iterator[None]:
    """A worker that outlives its test (the code under test failed to end it) is killed after it."""
    try:
        yield
    finally:
        if pid_file.is_file() and pid_file.read_text().endswith("\n") and not gone(pid := int(pid_file.read_text())):
            os.kill(pid, signal.SIGKILL)


NEEDS_PROC = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="no /proc to see a process end in")


def mask() -> set[int] | None:
    return None if MASK is None else os.sched_getaffinity(0)


@pytest.fixture(autouse=True)
def _on_the_cores_it_had_at_import():
    """A test that leaves this process pinned fails (its own assert), not the tests after it."""
    yield
    if MASK is not None and os.sched_getaffinity(0) != MASK:
        os.sched_setaffinity(0, MASK)


def play_jobs(jobs, runs, progress):
    """``batches.play_jobs``, this process on the cores it had before, after it (returned or raised)."""
    before = mask()
    try:
        return batches.play_jobs(jobs, runs, progress)
    finally:
        assert mask() == before, "play_jobs left this process on other cores"


class Labels:
    """A progress display that keeps its stages' labels."""

    def __init__(self):
        self.labels = []

    def task(self, label, total=None, unit="step"):
        self.labels.append(label)

    def update(self, n=1):
        pass

    def watch(self, check):
        pass


def test_a_second_process_plays_the_learned_policies_and_the_progress_names_them(monkeypatch):
    def play(group, runs, model=None, progress=None):  # who played it, and with which model
        return {group[0].name: [(os.getpid(), model)]}

    loaded = []

    def load_policies(specs):  # in the process that plays them
        loaded.extend((os.getpid(), s.name) for s in specs if s.kind == "learned")
        return {s.name: f"model of {s.name}" for s in specs if s.kind == "learned"}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", load_policies)
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    names = [("osc", "analytic"), ("mpc", "analytic"), ("sac_torque", "learned"), ("ppo_torque", "learned")]
    jobs = [([ControllerSpec(name, kind)], [0, 1]) for name, kind in names]
    runs = [(0, None, episodes.Run(SCENARIOS["circle"], seed)) for seed in (0, 1)]
    progress = Labels()
    played = play_jobs(jobs, runs, progress)  # type: ignore[arg-type]
    assert progress.labels == [
        "batch 1/4 (osc): 2 episodes",
        "batch 2/4 (mpc): 2 episodes",
        "batches 3-4 (sac_torque, ppo_torque, in a second process)",
    ]
    here = os.getpid()
    assert [logs[name] for logs, (name, _) in zip(played, names, strict=True)][:2] == [[(here, None)]] * 2
    (sac_pid, sac_model), (ppo_pid, ppo_model) = played[2]["sac_torque"][0], played[3]["ppo_torque"][0]
    assert sac_pid == ppo_pid != here and (sac_model, ppo_model) == ("model of sac_torque", "model of ppo_torque")
    assert [name for pid, name in loaded if pid == here] == []  # this process loads no policy


def test_with_learned_policies_only_the_first_plays_here(monkeypatch):
    monkeypatch.setattr(batches, "play", lambda group, runs, model=None, progress=None: {group[0].name: os.getpid()})
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    jobs = [([ControllerSpec(name, "learned")], [0]) for name in ("sac_torque", "ppo_torque", "sac_residual")]
    progress = Labels()
    played = play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], progress)
    second = "batches 2-3 (ppo_torque, sac_residual, in a second process)"
    assert progress.labels == ["batch 1/3 (sac_torque): 1 episode", second]
    assert played[0]["sac_torque"] == os.getpid() != played[1]["ppo_torque"] == played[2]["sac_residual"]


def test_a_policy_the_second_process_cannot_load_ends_the_run_at_once(tmp_path, monkeypatch):
    # Each step of this process's batch asks for the worker's error (progress.watch); once the worker
    # has failed, the run raises at the next steps, long before this batch's end, however long the
    # load took. Before, a 10 s budget from the start: a load slower than that failed the test.
    failed, after = tmp_path / "failed", []

    def play(group, runs, model=None, progress=None):  # this process's batch: until the load failed, then 1000 steps
        progress.task(group[0].name)
        for k in range(6000):  # a minute at most
            progress.set(k)
            if failed.exists():
                break
            time.sleep(0.01)
        for k in range(1000):
            progress.update()
            after.append(k)
            time.sleep(0.01)
        return {}

    def load_policy(spec):
        failed.touch()
        raise UsageError(f"{spec.name} (policy.zip): cannot load it")

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policy", load_policy)
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("broken", "learned")], [0])]
    with pytest.raises(UsageError, match=r"^broken \(policy.zip\): cannot load it$"):
        play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Progress(enabled=False))
    assert failed.exists() and len(after) < 1000  # raised while this process's batch played, not after it


@NEEDS_PROC
def test_an_interrupted_run_stops_the_second_process(tmp_path, monkeypatch):
    pid_file = tmp_path / "worker.pid"

    def play(group, runs, model=None, progress=None):
        if progress is not None:  # the first batch plays here: Ctrl-C while the worker plays
            started(pid_file)
            raise KeyboardInterrupt
        pid_file.write_text(f"{os.getpid()}\n")  # a learned policy's batch in the worker: a long one
        time.sleep(60.0)
        return {}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})  # no model files here
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    jobs = [([ControllerSpec(f"policy_{k}", "learned")], [0]) for k in range(4)]
    with ended_afterwards(pid_file):
        with pytest.raises(KeyboardInterrupt):
            play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Progress(enabled=False))
        assert gone(started(pid_file))  # the worker ended with the run, its batch not waited for


@NEEDS_TWO_CORES
def test_each_process_plays_on_its_half_of_the_cores(monkeypatch):
    from puma_env.batch import machine_cores

    halves = batches.core_halves()
    before = os.sched_getaffinity(0)

    def play(group, runs, model=None, progress=None):  # the cores it played on, and its rollouts' threads
        return {group[0].name: (os.sched_getaffinity(0), machine_cores())}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("sac_torque", "learned")], [0])]
    played = play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Labels())
    mine, theirs = halves
    assert played == [{"osc": (mine, len(mine))}, {"sac_torque": (theirs, len(theirs))}]
    assert mine.isdisjoint(theirs) and mine | theirs == before
    assert os.sched_getaffinity(0) == before  # this process on all its cores again


def test_the_worker_leaves_ctrl_c_to_this_process(monkeypatch):
    import signal

    def play(group, runs, model=None, progress=None):  # the SIGINT handler of the process that plays
        return {group[0].name: (os.getpid(), signal.getsignal(signal.SIGINT))}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("sac_torque", "learned")], [0])]
    here, there = play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Labels())
    assert here["osc"] == (os.getpid(), signal.default_int_handler)  # this process gets the KeyboardInterrupt
    assert there["sac_torque"][0] != os.getpid() and there["sac_torque"][1] == signal.SIG_IGN


def test_a_policy_of_two_batches_is_loaded_once(monkeypatch):
    loaded = []
    monkeypatch.setattr(batches, "load_policy", lambda spec: loaded.append(spec.name) or f"model of {spec.name}")
    specs = [ControllerSpec("osc"), ControllerSpec("sac_torque", "learned"), ControllerSpec("sac_torque", "learned")]
    assert batches.load_policies(specs) == {"sac_torque": "model of sac_torque"} and loaded == ["sac_torque"]


def test_the_batches_split_between_the_processes():
    analytic, learned = [ControllerSpec("osc"), ControllerSpec("mpc")], ControllerSpec("sac_torque", "learned")
    assert batches.process_split([analytic[:1], analytic[1:], [learned], [learned]]) == ([0, 1], [2, 3])
    assert batches.process_split([[learned], [learned]]) == ([0], [1])  # learned only: the first plays here
    assert batches.process_split([analytic]) == ([0], [])


@NEEDS_TWO_CORES
def test_an_odd_core_is_this_processs_and_the_mask_comes_back_after_an_error(monkeypatch):
    before = os.sched_getaffinity(0)
    with monkeypatch.context() as patch:
        patch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2})
        assert batches.core_halves() == ({0, 1}, {2})  # the analytic batch, the most physics, gets two
    mine = batches.core_halves()[0]
    with pytest.raises(KeyboardInterrupt), batches.on_cores(mine):
        assert os.sched_getaffinity(0) == mine
        raise KeyboardInterrupt
    assert os.sched_getaffinity(0) == before


def test_a_worker_killed_midway_is_one_error_naming_it(monkeypatch):
    import signal

    def play(group, runs, model=None, progress=None):
        if group[0].kind == "learned":  # in the worker: as the system's out-of-memory killer would
            os.kill(os.getpid(), signal.SIGKILL)
        progress.task(group[0].name, 300)
        for k in range(300):
            progress.set(k)
            time.sleep(0.01)
        return {}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("sac_torque", "learned")], [0])]
    with pytest.raises(batches.WorkerLost, match=r"^the second process, which plays the learned policies' batches"):
        play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Progress(enabled=False))


def test_puma_eval_reports_a_lost_worker_in_one_line_and_exits_1(tmp_path, capsys, monkeypatch):
    from train.evaluation import cli

    def evaluate(*args, **kwargs):
        raise batches.lost("plays the learned policies' batches")

    monkeypatch.setattr(cli, "evaluate", evaluate)
    out = tmp_path / "out"
    code = cli.main(["--controllers", "osc", "--scenarios", "nominal", "--no-figures", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and not out.exists()
    assert err.endswith("puma-eval: error: the second process, which plays the learned policies' batches, ended "
                        "abruptly (killed, e.g. for lack of memory, or crashed)\n")  # fmt: skip


def _killed() -> None:
    import signal

    os.kill(os.getpid(), signal.SIGKILL)


def test_the_kp_sweeps_worker_killed_is_one_error_naming_it(monkeypatch):
    from train.evaluation import figure_runs

    monkeypatch.setattr(figure_runs, "machine_cores", lambda: 2)
    with figure_runs.beside("runs C3's kp sweep", _killed) as result, pytest.raises(batches.WorkerLost) as error:
        result()
    assert str(error.value).startswith("the second process, which runs C3's kp sweep, ended abruptly")


def test_a_run_the_system_will_not_pin_goes_on_unpinned(monkeypatch):
    def refused(pid, cores):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setaffinity", refused)  # in the worker too: it is forked after this
    monkeypatch.setattr(batches, "play", lambda group, runs, model=None, progress=None: {group[0].name: os.getpid()})
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    monkeypatch.setattr(batches, "machine_cores", lambda: 2)
    monkeypatch.setattr(batches, "core_halves", lambda: ({0}, {1}))
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("sac_torque", "learned")], [0])]
    here, there = play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Labels())
    assert here["osc"] == os.getpid() != there["sac_torque"]


def _write_pid_then_sleep(pid_file: Path) -> None:
    pid_file.write_text(f"{os.getpid()}\n")
    time.sleep(60.0)


@NEEDS_PROC
def test_ctrl_c_beside_the_kp_sweep_ends_its_worker_without_waiting_for_it(tmp_path, monkeypatch):
    from train.evaluation import figure_runs

    monkeypatch.setattr(figure_runs, "machine_cores", lambda: 2)
    pid_file = tmp_path / "worker.pid"
    with ended_afterwards(pid_file):
        with (
            pytest.raises(KeyboardInterrupt),
            figure_runs.beside("runs C3's kp sweep", _write_pid_then_sleep, pid_file),
        ):
            started(pid_file)
            raise KeyboardInterrupt
        assert gone(started(pid_file))  # ended, not waited for (its worker ignores the Ctrl-C itself)


@pytest.fixture
def two_torch_threads():
    """Torch on 2 threads in the test (a caller's own setting), as it was after."""
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield torch
    torch.set_num_threads(before)


def test_loading_the_policies_leaves_torchs_thread_count_as_it_was(two_torch_threads):
    from train.evaluation.specs import POLICIES_DIR, policy_spec

    loaded = batches.load_policies([policy_spec(POLICIES_DIR / "sac_torque")])
    assert list(loaded) == ["sac_torque"] and two_torch_threads.get_num_threads() == 2


@pytest.mark.parametrize("cores", [1, 2])
def test_the_learned_batches_play_on_one_torch_thread_and_the_callers_count_comes_back(
    cores, two_torch_threads, monkeypatch
):
    def play(group, runs, model=None, progress=None):  # the process and torch thread count it played with
        return {group[0].name: (os.getpid(), two_torch_threads.get_num_threads())}

    monkeypatch.setattr(batches, "play", play)
    monkeypatch.setattr(batches, "load_policies", lambda specs: {})
    monkeypatch.setattr(batches, "machine_cores", lambda: cores)
    jobs = [([ControllerSpec("osc")], [0]), ([ControllerSpec("sac_torque", "learned")], [0])]
    _, there = play_jobs(jobs, [(0, None, episodes.Run(SCENARIOS["circle"], 0))], Labels())
    assert there["sac_torque"][1] == 1 and (there["sac_torque"][0] != os.getpid()) == (cores == 2)
    assert two_torch_threads.get_num_threads() == 2  # this process's count, as the caller set it


_HANDED: list = []  # what a worker's start was given, in the worker


def _keep(*args):
    _HANDED.extend(args)


def _handed():
    return [value() for value in _HANDED]


def test_a_forked_worker_starts_with_what_it_is_handed_unpickled():
    with batches.forked_worker(_keep, lambda: "a lambda", lambda: "no pickle takes") as pool:
        assert pool.submit(_handed).result() == ["a lambda", "no pickle takes"]
    assert _HANDED == []  # set in the worker only
