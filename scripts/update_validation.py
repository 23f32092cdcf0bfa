"""Regenerate the `cpm3prc reproduce` output block of docs/validation.md.

Run:  python scripts/update_validation.py
tests/test_reproduce.py checks that every row id of the current table is in that page.
"""

from pathlib import Path

from cpm3prc import reproduce

PAGE = Path(__file__).resolve().parents[1] / "docs" / "validation.md"
BEGIN, END = "<!-- reproduce:begin -->", "<!-- reproduce:end -->"


def main() -> None:
    text = PAGE.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    block = "\n```text\n" + reproduce.format_table(reproduce.rows()) + "\n```\n"
    PAGE.write_text(head + BEGIN + block + END + tail)


if __name__ == "__main__":
    main()
