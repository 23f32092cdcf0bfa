"""docs/errors.md stays true: its tables are read and checked against the code, and every
command of its examples table is run (with and without --json)."""

import json
import re
import shlex
from pathlib import Path

import pytest

from cpm3prc.design import _chunks
from cpm3prc.cli import _common as C
from conftest import run_cli
from cpm3prc.params import DOMAIN, CPMParameters

DOC = Path(__file__).resolve().parents[1] / "docs" / "errors.md"


def _table(marker: str) -> list[list[str]]:
    """Rows (cells stripped) of the Markdown table right after ``<!-- marker ... -->``."""
    text = DOC.read_text()
    start = text.index(f"<!-- {marker}")
    lines = text[start:].splitlines()[1:]
    rows = []
    for line in lines[2:]:  # header and separator
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split(" | ")])
    assert rows, marker
    return rows


def test_exit_code_table_is_the_code():
    rows = _table("exit-codes")
    documented = {int(code): name.strip("`") for code, name, _ in rows}
    actual = {getattr(C, n): n for n in dir(C) if n.startswith("EXIT_") and n != "EXIT_CODES"}
    assert documented == actual
    assert list(documented) == list(C.EXIT_CODES)  # every code of the one table, in its order
    for code, _, meaning in rows:  # the page explains the code's short meaning, which it starts with
        assert meaning.startswith(C.EXIT_CODES[int(code)]), (code, meaning)


def test_domain_table_is_the_declared_domain():
    rows = _table("domain-table")
    documented = {r[0].strip("`"): (float(r[1]), float(r[2])) for r in rows}
    assert documented == {k: (float(f"{lo:g}"), float(f"{hi:g}")) for k, (lo, hi, _) in DOMAIN.items()}
    assert set(documented) == set(CPMParameters.model_fields)


def test_reasons_table_is_the_list_of_reasons():
    assert tuple(r[0].strip("`") for r in _table("reasons-table")) == _chunks.INVALID_REASONS


def _examples():
    return [(r[0].strip("`"), int(r[1]), r[2]) for r in _table("cli-examples")]


@pytest.mark.parametrize("use_json", [False, True], ids=["text", "json"])
@pytest.mark.parametrize("command, code, message", _examples(), ids=[e[0][8:40] for e in _examples()])
def test_documented_examples(command, code, message, use_json, capsys):
    argv = shlex.split(command)[1:] + (["--json"] if use_json else [])
    got, out, err = run_cli(argv, capsys)
    assert got == code, (command, out, err)
    assert message in err, err
    assert "Traceback" not in err
    if use_json:
        data = json.loads(out)  # stdout is valid JSON, also for an error
        if code == 2:
            assert set(data["error"]) == {"type", "message", "field"} and message in data["error"]["message"]
    elif code == 2:
        assert out == ""


def test_rules_section_names_every_rule_heading():
    text = DOC.read_text()
    for heading in ("## The rules", "## The command line", "### Exit codes", "### Declared domain of each field"):
        assert heading in text
    assert re.search(r'\{"error": \{"type", "message",\s+"field"\}\}', text)
