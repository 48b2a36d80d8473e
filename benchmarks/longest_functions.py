"""The longest functions of the package, for keeping them on a screen (issue 13).

Counts the lines of each function's body without its docstring, blank lines and
comment-only lines. Run from the repository: ``python benchmarks/longest_functions.py``
(``--top N``, ``--root DIR`` for another checkout, e.g. an older commit's
``git worktree``). A function over :data:`LIMIT` code lines needs a reason: a
comment ``# long: why`` on its ``def`` line or on the line before it (before its
decorators); :func:`too_long` lists those without one (tests/test_function_length.py
keeps the list empty).
"""

from __future__ import annotations

import argparse
import ast
import io
import re
import tokenize
from pathlib import Path

__all__ = ["LIMIT", "function_lengths", "main", "too_long"]

#: code lines a function may have without a ``# long: why`` comment
LIMIT = 80

_REASON = re.compile(r"#\s*long:\s*\S")


def _code_lines(source: str) -> set[int]:
    """Line numbers that hold code (not only a comment, blank or a docstring token)."""
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in (
            tokenize.COMMENT,
            tokenize.NL,
            tokenize.NEWLINE,
            tokenize.INDENT,
            tokenize.DEDENT,
            tokenize.ENDMARKER,
        ):
            continue
        lines.update(range(tok.start[0], tok.end[0] + 1))
    return lines


def _functions(root: Path) -> list[tuple[int, Path, ast.FunctionDef | ast.AsyncFunctionDef]]:
    """``(code lines, file, node)`` of every function under ``root``."""
    out = []
    for path in sorted(root.rglob("*.py")):
        source = path.read_text()
        code = _code_lines(source)
        for node in ast.walk(ast.parse(source)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            body = node.body
            skip: set[int] = set()
            first = body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                if isinstance(first.value.value, str):  # the docstring
                    skip = set(range(first.lineno, (first.end_lineno or first.lineno) + 1))
            span = range(node.lineno, (node.end_lineno or node.lineno) + 1)
            n = sum(1 for k in span if k in code and k not in skip)
            out.append((n, path, node))
    return out


def function_lengths(root: Path) -> list[tuple[int, str]]:
    """``(code lines, "module:function")`` of every function under ``root``, longest first."""
    out = [(n, f"{path.relative_to(root)}:{node.name}") for n, path, node in _functions(root)]
    return sorted(out, reverse=True)


def too_long(root: Path, limit: int = LIMIT) -> list[str]:
    """``"file:line function (n code lines)"`` of each function over ``limit`` code lines
    without a ``# long: why`` comment on its ``def`` line or the line before it."""
    out = []
    for n, path, node in _functions(root):
        if n <= limit:
            continue
        lines = path.read_text().splitlines()
        first = min([node.lineno] + [d.lineno for d in node.decorator_list])
        near = [lines[node.lineno - 1]] + ([lines[first - 2]] if first >= 2 else [])
        if not any(_REASON.search(line) for line in near):
            out.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({n} code lines)")
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1] / "src")
    p.add_argument("--top", type=int, default=15)
    args = p.parse_args(argv)
    lengths = function_lengths(args.root)
    for n, name in lengths[: args.top]:
        print(f"{n:5d}  {name}")
    over = sum(1 for n, _ in lengths if n > 60)
    print(f"{len(lengths)} functions, {over} over 60 code lines")
    for line in too_long(args.root):
        print(f"over {LIMIT} code lines without a '# long: why' comment: {line}")


if __name__ == "__main__":
    main()
