"""The command lines' help layout: text wrapped to the terminal at spaces only, so a path, a
hyphenated word or a default list is never cut in two (argparse's own formatter breaks at hyphens
and inside long words); ``WrappedRawFormatter`` keeps the description's and epilog's lines as written
(tables, lists, examples) and wraps each one that is wider than the terminal."""

from __future__ import annotations

import argparse
import re
import textwrap

# "  name  description": a row of a two-column list wraps under its description.
_TABLE_ROW = re.compile(r"^(\s*\S+(?: \S+)*? {2,})\S")
_CONTINUATION = 4  # further indent [columns] of a wrapped line that is no table row


def wrap_line(line: str, width: int) -> list[str]:
    """``line`` as lines of at most ``width`` columns, broken at spaces only."""
    if len(line) <= width:
        return [line]
    lead = len(line) - len(line.lstrip(" "))
    row = _TABLE_ROW.match(line) if lead else None
    # A paragraph's continuation is flush with it; an item's is under its second column (a table
    # row's) or further in than the item.
    hang = len(row.group(1)) if row else lead + _CONTINUATION if lead else 0
    if hang > width // 2:  # a narrow terminal: the continuation keeps room for its words
        hang = lead + _CONTINUATION if lead + _CONTINUATION <= width // 2 else 0
    return textwrap.wrap(
        line.strip(),
        width=width,
        initial_indent=" " * lead,
        subsequent_indent=" " * hang,
        break_long_words=False,
        break_on_hyphens=False,
    )


def _wrap(text: str, width: int, indent: str = "") -> list[str]:
    return textwrap.wrap(
        text,
        width=width,
        initial_indent=indent,
        subsequent_indent=indent,
        break_long_words=False,
        break_on_hyphens=False,
    )


class HelpFormatter(argparse.HelpFormatter):
    """argparse's formatter, breaking lines at spaces only."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        return _wrap(" ".join(text.split()), width)

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return "\n".join(_wrap(" ".join(text.split()), width, indent))


class WrappedRawFormatter(HelpFormatter):
    """The description's and epilog's lines kept as written, each wider than the help wrapped."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return "\n".join(
            indent + wrapped if wrapped else ""
            for line in text.splitlines()
            for wrapped in (wrap_line(line, width) if line.strip() else [""])
        )


def command_parser(prog: str, doc: str) -> argparse.ArgumentParser:
    """A command's parser as the project's commands make it: ``prog`` as its usage names it, the
    first paragraph of ``doc`` (its module's docstring) as its description, its help broken at
    spaces only (``HelpFormatter``)."""
    return argparse.ArgumentParser(prog=prog, description=doc.split("\n\n")[0], formatter_class=HelpFormatter)
