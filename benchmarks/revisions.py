"""Two revisions of this repository side by side, for comparing code changes on a machine whose
speed drifts: ``commits_of`` checks the revisions, ``worktrees`` checks each out into a temporary
git worktree (removed again at the end); a benchmark then times each in alternating processes with
``PYTHONPATH`` set to its worktree."""

from __future__ import annotations

import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from puma_env.validation import whole_rule


def git(*args: str, cwd: Path) -> str:
    """The stdout of ``git ARGS`` in ``cwd``, stripped; CalledProcessError when it fails."""
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def commits_of(revisions: Sequence[str]) -> tuple[Path, list[str]]:
    """The repository this file is in and the commit each revision names (ValueError for one that
    names none)."""
    repo = Path(git("rev-parse", "--show-toplevel", cwd=Path(__file__).parent))
    commits = []
    for revision in revisions:
        try:
            commits.append(git("rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}", cwd=repo))
        except subprocess.CalledProcessError:
            raise ValueError(f"--revisions: {revision!r} names no commit of {repo}") from None
    return repo, commits


def comparison_problem(revisions: Sequence[str], rounds: int) -> str | None:
    """What is wrong with comparing ``revisions`` over ``rounds`` rounds (None: nothing), checked
    before any worktree or measurement."""
    if len(revisions) < 2:
        return f"--revisions needs at least two revisions, got {list(revisions)}"
    if rounds < 1:
        return f"--rounds must be {whole_rule(1)}, got {rounds}"
    try:
        commits_of(revisions)
    except ValueError as error:
        return str(error)
    return None


@contextmanager
def worktrees(revisions: Sequence[str], prefix: str) -> Iterator[tuple[Path, list[Path]]]:
    """A temporary folder and, in it, one detached worktree per revision (``commits_of``)."""
    repo, commits = commits_of(revisions)
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        trees: list[Path] = []
        try:
            for k, commit in enumerate(commits):
                tree = Path(tmp) / f"rev{k}"
                git("worktree", "add", "--detach", "--quiet", str(tree), commit, cwd=repo)
                trees.append(tree)
            yield Path(tmp), trees
        finally:
            for tree in trees:
                git("worktree", "remove", "--force", str(tree), cwd=repo)
