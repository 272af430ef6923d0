"""The architecture rules that import-linter cannot state (docs/architecture.md).

- No module imports a private module (or a private name) of another package: what is shared
  has a public name in its package's ``__init__``.
- No function is longer than :data:`MAX_CODE_LINES` lines of code, outside the numeric
  kernels listed in :data:`KERNELS`, each with the reason it stays whole.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import fewbeam

PACKAGE = Path(fewbeam.__file__).parent

#: Lines of code (not blank, not a comment, not the docstring) a function may have.
MAX_CODE_LINES = 80

#: Functions allowed to be longer, as ``"path/in/package.py:function"``, and why.
KERNELS: dict[str, str] = {
    "vehicle/_remus.py:_rhs": (
        "the REMUS 100 equations of motion (Fossen 2021 ch. 6-8): one mass, Coriolis, "
        "damping, lift, restoring and control sum, read against the book term by term"
    ),
}


def _modules() -> Iterator[tuple[Path, ast.Module]]:
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path, ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _owner(dotted: str) -> str:
    """The top-level package (or module) of ``fewbeam`` a dotted name belongs to."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else ""


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path, tree: ast.Module) -> Iterator[tuple[int, str, list[str]]]:
    """(line, absolute module, imported names) of every ``fewbeam`` import in ``tree``."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            yield node.lineno, module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, []


def _private(part: str) -> bool:
    return part.startswith("_") and not part.startswith("__")


def test_no_package_imports_another_package_private_module() -> None:
    found = []
    for path, tree in _modules():
        owner = _owner(_module_name(path))
        for line, module, names in _imports(path, tree):
            if not module.startswith("fewbeam") or _owner(module) == owner:
                continue
            private = [p for p in module.split(".")[1:] if _private(p)]
            private += [n for n in names if _private(n)]
            if private:
                found.append(f"{path.relative_to(PACKAGE)}:{line}: {module} {private}")
    assert not found, "private imports across packages:\n" + "\n".join(found)


def _code_lines(lines: list[str], node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    skip: set[int] = set()
    first = node.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        skip = set(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    count = 0
    for number in range(node.lineno, (node.end_lineno or node.lineno) + 1):
        text = lines[number - 1].strip()
        if number not in skip and text and not text.startswith("#"):
            count += 1
    return count


def test_no_function_longer_than_the_limit_outside_the_kernels() -> None:
    long = {}
    for path, tree in _modules():
        lines = path.read_text(encoding="utf-8").splitlines()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = _code_lines(lines, node)
                if n > MAX_CODE_LINES:
                    long[f"{path.relative_to(PACKAGE).as_posix()}:{node.name}"] = n
    over = {k: n for k, n in long.items() if k not in KERNELS}
    assert not over, f"functions over {MAX_CODE_LINES} lines of code: {over}"
    stale = sorted(set(KERNELS) - set(long))
    assert not stale, f"listed as long kernels but no longer long (drop them): {stale}"
