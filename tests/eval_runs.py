"""``puma-eval`` run in the test's process, as the CLI tests call it."""

from __future__ import annotations

from train.evaluation import cli as evaluate


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """``puma-eval ARGV``'s exit code, stdout and stderr."""
    code = evaluate.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err
