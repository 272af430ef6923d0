"""docs/cli.md against the typer app: the generated reference is current, the prose agrees."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import pytest
import typer

from fewbeam.cli import app
from fewbeam.cli_reference import BEGIN, END, main, render_reference, replace_reference
from fewbeam.errors import InputError

DOC = Path(__file__).parents[2] / "docs" / "cli.md"
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
#: A command's hand-written section: ``## `fewbeam NAME SYNOPSIS` ``.
SECTION = re.compile(r"^## `fewbeam ([a-z][a-z-]*)([^`]*)`$", re.MULTILINE)


def prose() -> str:
    """docs/cli.md without its generated part."""
    text = DOC.read_text(encoding="utf-8")
    return text[: text.index(BEGIN)] + text[text.index(END) :]


def app_options() -> dict[str, set[str]]:
    """Each command's option names ("" for the root's), the help option left out."""
    root = typer.main.get_command(app)
    ctx = typer.Context(root, info_name="fewbeam", **root.context_settings)
    out = {"": {o for p in root.get_params(ctx) for o in (*p.opts, *p.secondary_opts)}}
    for name, command in root.commands.items():  # type: ignore[attr-defined]
        sub_ctx = typer.Context(command, info_name=name, parent=ctx)
        help_option = command.get_help_option(sub_ctx)
        params = [p for p in command.get_params(sub_ctx) if p is not help_option]
        out[name] = {o for p in params for o in (*p.opts, *p.secondary_opts) if o.startswith("--")}
    return out


def test_docs_cli_md_reference_is_up_to_date() -> None:
    text = DOC.read_text(encoding="utf-8")
    updated = replace_reference(text, render_reference(app), where=str(DOC))
    assert updated == text, "docs/cli.md: the options reference is out of date: make docs-cli"


def test_every_command_has_a_section_and_its_synopsis_lists_its_options() -> None:
    options = app_options()
    sections = {name: synopsis for name, synopsis in SECTION.findall(prose())}
    assert sorted(sections) == sorted(name for name in options if name)
    for name, synopsis in sections.items():
        assert set(OPTION.findall(synopsis)) == options[name], f"## `fewbeam {name} ...`"


def test_every_option_the_prose_names_exists() -> None:
    known = set().union(*app_options().values())
    named = set(OPTION.findall(prose()))
    assert named, "the pattern finds the options docs/cli.md names"
    assert named <= known, f"docs/cli.md names options the app lacks: {sorted(named - known)}"


def toy_app() -> typer.Typer:
    toy = typer.Typer(name="toy", help="A toy.", add_completion=False)
    group = typer.Typer(help="Nested commands.")
    toy.add_typer(group, name="group")

    @toy.command("first")
    def _first(
        path: Annotated[str, typer.Argument(help="Where.")],
        level: Annotated[int, typer.Option("--level", help="How loud.")] = 3,
        secret: Annotated[bool, typer.Option("--secret", hidden=True)] = False,
    ) -> None:
        """The first command.

        More about it.
        """

    @toy.command("hidden", hidden=True)
    def _hidden() -> None:
        """Not listed."""

    @group.command("leaf")
    def _leaf(flag: Annotated[bool, typer.Option("--flag", help="A flag.")] = False) -> None:
        """A nested command."""

    del _first, _hidden, _leaf
    return toy


def test_render_reference_walks_the_tree_in_order_and_leaves_out_hidden_things() -> None:
    text = render_reference(toy_app(), prog_name="toy")
    headings = re.findall(r"^### `(.*)`$", text, re.MULTILINE)
    assert headings == ["toy", "toy first", "toy group", "toy group leaf"]
    assert "More about it." in text
    assert "How loud." in text
    assert "default: 3" in text
    assert "--secret" not in text
    assert "hidden" not in text
    assert text.count("--help") == 1  # with the root's options only
    assert "\n\n\n" not in text
    assert text.endswith("`: A flag.\n")


def test_replace_reference_keeps_the_prose_and_is_idempotent() -> None:
    doc = f"# Title\n\nbefore\n\n{BEGIN}\nold text\n{END}\n\nafter\n"
    once = replace_reference(doc, "new text")
    assert once == f"# Title\n\nbefore\n\n{BEGIN}\n\nnew text\n\n{END}\n\nafter\n"
    assert replace_reference(once, "new text") == once


@pytest.mark.parametrize(
    "doc",
    [
        "no markers\n",
        f"{BEGIN}\nonly the start\n",
        f"{END}\n{BEGIN}\n",
        f"{BEGIN}\n{BEGIN}\n{END}\n",
    ],
)
def test_replace_reference_without_one_pair_of_markers_raises(doc: str) -> None:
    with pytest.raises(InputError, match=r"^cli\.md: expected one line .* and, after it, one line"):
        replace_reference(doc, "x", where="cli.md")


def test_main_writes_checks_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stale = tmp_path / "cli.md"
    stale.write_text(f"# CLI\n\n{BEGIN}\nold\n{END}\n", encoding="utf-8")
    assert main(["--check", str(stale)]) == 1
    assert "out of date" in capsys.readouterr().err
    assert "old" in stale.read_text(encoding="utf-8")  # --check writes nothing
    assert main([str(stale)]) == 0
    written = stale.read_text(encoding="utf-8")
    assert "### `fewbeam replay`" in written
    assert main([str(stale)]) == 0  # a second run changes nothing
    assert stale.read_text(encoding="utf-8") == written
    assert main(["--check", str(stale)]) == 0
    capsys.readouterr()
    assert main([str(tmp_path / "none.md")]) == 2
    assert capsys.readouterr().err.startswith(f"error: {tmp_path / 'none.md'}: ")
    unmarked = tmp_path / "plain.md"
    unmarked.write_text("# CLI\n", encoding="utf-8")
    assert main([str(unmarked)]) == 2
    assert capsys.readouterr().err.startswith(f"error: {unmarked}: expected one line")
