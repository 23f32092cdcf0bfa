"""Plain-text tables for the command-line reports."""

from __future__ import annotations

from typing import Sequence


def text_table(head: Sequence, body: Sequence[Sequence], *, align: str = "left", rule: bool = False) -> list[str]:
    """Lines of a table with columns two spaces apart, each as wide as its widest cell.

    ``align`` is ``"left"`` or ``"right"``; ``rule`` adds a line of dashes under the head.
    """
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    pad = str.ljust if align == "left" else str.rjust

    def line(cells) -> str:
        return "  ".join(pad(str(c), w) for c, w in zip(cells, widths)).rstrip()

    return [line(head)] + ([line(["-" * w for w in widths])] if rule else []) + [line(b) for b in body]
