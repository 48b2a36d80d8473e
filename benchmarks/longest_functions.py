"""The longest functions of the package, for keeping them on a screen (issue 13).

Counts the lines of each function's body without its docstring, blank lines and
comment-only lines. Run from the repository: ``python benchmarks/longest_functions.py``
(``--top N``, ``--root DIR`` for another checkout, e.g. an older commit's
``git worktree``).
"""

from __future__ import annotations

import argparse
import ast
import io
import tokenize
from pathlib import Path

__all__ = ["function_lengths", "main"]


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


def function_lengths(root: Path) -> list[tuple[int, str]]:
    """``(code lines, "module:function")`` of every function under ``root``, longest first."""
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
            out.append((n, f"{path.relative_to(root)}:{node.name}"))
    return sorted(out, reverse=True)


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


if __name__ == "__main__":
    main()
