"""The options reference of ``docs/cli.md``, rendered from the typer app.

``make docs-cli`` (``python -m fewbeam.cli_reference docs/cli.md``) replaces the text between
the :data:`BEGIN` and :data:`END` lines of ``docs/cli.md`` with :func:`render_reference` of
:data:`fewbeam.cli.app`, and leaves the hand-written prose around it alone;
``tests/cli/test_cli_reference.py`` fails when the file is out of date. Each command gets its
summary, its usage and one line per argument and option, with the names and help that
``fewbeam COMMAND --help`` prints (plain text: no rich formatting, no line wrapping, so the
output does not depend on the terminal).
"""

from __future__ import annotations

import argparse
import inspect
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import typer
from typer.core import TyperCommand, TyperGroup

from fewbeam.cli import app
from fewbeam.errors import InputError
from fewbeam.io import write_text_atomic

__all__ = ["BEGIN", "END", "main", "render_reference", "replace_reference"]

#: The line after which the generated reference starts.
BEGIN = (
    "<!-- begin options reference: generated from fewbeam.cli.app by `make docs-cli`; "
    "edit the commands' help, not this text -->"
)
#: The line before which the generated reference ends.
END = "<!-- end options reference -->"

Command = TyperCommand | TyperGroup


def _typer_command(command: object, where: str) -> Command:
    if not isinstance(command, TyperCommand | TyperGroup):
        raise TypeError(f"{where}: expected a typer command (got {type(command).__name__})")
    return command


def _walk(command: Command, ctx: typer.Context) -> Iterator[tuple[Command, typer.Context]]:
    """``command`` and, depth first in their declared order, its visible subcommands."""
    yield command, ctx
    if isinstance(command, TyperGroup):
        for name, sub in command.commands.items():
            if not sub.hidden:
                child = _typer_command(sub, f"{ctx.command_path} {name}")
                yield from _walk(child, typer.Context(child, info_name=name, parent=ctx))


def _section(command: Command, ctx: typer.Context, *, help_option: bool) -> list[str]:
    """The Markdown of one command: heading, summary, usage, one line per parameter."""
    usage = " ".join([ctx.command_path, *command.collect_usage_pieces(ctx)])
    lines = [f"### `{ctx.command_path}`", ""]
    if command.help:
        lines += [inspect.cleandoc(command.help), ""]
    lines += ["```", usage, "```", ""]
    skipped = None if help_option else command.get_help_option(ctx)
    for param in command.get_params(ctx):
        record = param.get_help_record(ctx)
        if param is skipped or record is None:  # the help option, or a hidden parameter
            continue
        names, text = record
        help_text = " ".join(text.split())
        lines.append(f"- `{names}`: {help_text}" if help_text else f"- `{names}`")
    return lines if lines[-1] else lines[:-1]


def render_reference(typer_app: typer.Typer, prog_name: str = "fewbeam") -> str:
    """The Markdown reference of a typer app: the root command, then every subcommand.

    Parameters
    ----------
    typer_app
        The application (:data:`fewbeam.cli.app`).
    prog_name
        The program's name, as the usage lines show it.

    Returns
    -------
    str
        One ``###`` section per command, in the order declared: its summary (the first
        paragraph of its help), its usage in a code block, then one list item per argument
        and option with the names and help of ``--help``. The help option is listed once,
        with the root's options.
    """
    root = _typer_command(typer.main.get_command(typer_app), prog_name)
    root_ctx = typer.Context(root, info_name=prog_name, **root.context_settings)
    sections = [
        "\n".join(_section(command, ctx, help_option=command is root))
        for command, ctx in _walk(root, root_ctx)
    ]
    return "\n\n".join(sections) + "\n"


def replace_reference(text: str, reference: str, *, where: str = "text") -> str:
    """``text`` with what lies between its :data:`BEGIN` and :data:`END` lines replaced.

    Parameters
    ----------
    text
        A Markdown document with one :data:`BEGIN` line and, after it, one :data:`END` line.
    reference
        What goes between them (:func:`render_reference`).
    where
        The document's name, for the error message.

    Raises
    ------
    InputError
        The markers are missing, repeated, or out of order.

    Examples
    --------
    >>> doc = f"# CLI\\n\\n{BEGIN}\\nold\\n{END}\\n\\nprose\\n"
    >>> replace_reference(doc, "new\\n") == f"# CLI\\n\\n{BEGIN}\\n\\nnew\\n\\n{END}\\n\\nprose\\n"
    True
    """
    begin, end = text.find(BEGIN), text.find(END)
    if text.count(BEGIN) != 1 or text.count(END) != 1 or end < begin:
        raise InputError(
            f"{where}: expected one line {BEGIN!r} and, after it, one line {END!r} "
            f"(found {text.count(BEGIN)} and {text.count(END)})"
        )
    return f"{text[: begin + len(BEGIN)]}\n\n{reference.strip()}\n\n{text[end:]}"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m fewbeam.cli_reference [--check] FILE``: bring FILE's reference up to date.

    Returns 0 when the file is (or now is) up to date, 1 with ``--check`` when it is out of
    date (nothing written), 2 when the file cannot be read or lacks the markers.
    """
    parser = argparse.ArgumentParser(
        prog="python -m fewbeam.cli_reference",
        description="Render the options reference of fewbeam's commands into a Markdown file.",
    )
    parser.add_argument("file", type=Path, help="The Markdown file (docs/cli.md).")
    parser.add_argument(
        "--check", action="store_true", help="Only report whether the file is up to date."
    )
    args = parser.parse_args(argv)
    path: Path = args.file
    try:
        text = path.read_text(encoding="utf-8")
        updated = replace_reference(text, render_reference(app), where=str(path))
    except OSError as exc:
        print(f"error: {path}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if updated == text:
        print(f"{path}: the options reference is up to date")
        return 0
    if args.check:
        print(
            f"error: {path}: the options reference is out of date: make docs-cli", file=sys.stderr
        )
        return 1
    print(f"wrote {write_text_atomic(path, updated)}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
