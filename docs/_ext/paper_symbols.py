"""Link the paper's symbols in the API reference to the matrix-model glossary.

Every mention of Fv, Sv, Fr, Sr, Fd, Sd, u_d (also written F_v, ..., u_d(0)),
O(l), O(l+1) and F_e in the text of the API pages becomes a ``:term:`` reference
to the glossary of the matrix-model tutorial (``docs/tutorials/plot_0_matrix_model.py``).
The references are resolved by Sphinx like any other: a symbol without a glossary
entry is a broken reference, hence a build error under ``-W``.
"""

from __future__ import annotations

import re
from typing import Any

from docutils import nodes
from sphinx import addnodes

__all__ = ["SYMBOLS", "link_symbols", "setup"]

#: spelling in the docstrings -> glossary term
SYMBOLS = {
    "Fv": "Fv", "F_v": "Fv", "Sv": "Sv", "S_v": "Sv", "Fr": "Fr", "F_r": "Fr",
    "Sr": "Sr", "S_r": "Sr", "Fd": "Fd", "F_d": "Fd", "Sd": "Sd", "S_d": "Sd",
    "u_d": "u_d", "u_d(0)": "u_d", "ud0": "u_d",
    "O(l)": "O(l)", "O(l+1)": "O(l)", "O(l + 1)": "O(l)", "F_e": "F_e",
}  # fmt: skip
_PATTERN = re.compile(
    r"(?<![\w.])("
    + "|".join(re.escape(s) for s in sorted(SYMBOLS, key=len, reverse=True))
    + r")(?![\w(])"
)
_SKIP = (nodes.literal_block, nodes.reference, addnodes.pending_xref, addnodes.desc_signature,
         nodes.title, nodes.raw, nodes.doctest_block, nodes.term)  # fmt: skip


def _xref(text: str, literal: bool) -> addnodes.pending_xref:
    ref = addnodes.pending_xref(
        "", refdomain="std", reftype="term", reftarget=SYMBOLS[text], refexplicit=True, refwarn=True
    )
    ref += nodes.literal(text, text) if literal else nodes.Text(text)
    return ref


def _inside_skipped(node: nodes.Node) -> bool:
    parent = node.parent
    while parent is not None:
        if isinstance(parent, _SKIP):
            return True
        parent = parent.parent
    return False


def link_symbols(doctree: nodes.document) -> int:
    """Replace the symbols in *doctree* by glossary references; return how many."""
    count = 0
    for lit in list(doctree.findall(nodes.literal)):
        if lit.astext() in SYMBOLS and not _inside_skipped(lit):
            lit.replace_self(_xref(lit.astext(), literal=True))
            count += 1
    for text in list(doctree.findall(nodes.Text)):
        if isinstance(text.parent, nodes.literal) or _inside_skipped(text):
            continue
        parts = _PATTERN.split(str(text))
        if len(parts) == 1:
            continue
        new: list[nodes.Node] = []
        for i, part in enumerate(parts):
            if i % 2:
                new.append(_xref(part, literal=False))
                count += 1
            elif part:
                new.append(nodes.Text(part))
        parent = text.parent
        index = parent.index(text)
        parent.remove(text)
        for j, node in enumerate(new):
            parent.insert(index + j, node)
    return count


def _on_doctree_read(app: Any, doctree: nodes.document) -> None:
    if app.env.docname.startswith("api/"):
        link_symbols(doctree)


def setup(app: Any) -> dict[str, Any]:
    app.connect("doctree-read", _on_doctree_read)
    return {"parallel_read_safe": True}
