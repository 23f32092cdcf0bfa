"""The README's example is executed, its comments match what it prints, and its two
commands are the ones CI runs."""

import ast
import contextlib
import io
import re
import tokenize
from decimal import Decimal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


#: The example blocks whose comments say what they print: (file, heading above the block).
EXAMPLES = [("README.md", "## Example"), ("README.md", "## Designing a new stage"),
            ("docs/getting_started.md", "## A first session")]


def _example(path: str = "README.md", heading: str = "## Example") -> str:
    text = (ROOT / path).read_text()
    section = text[text.index(heading):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def _comments(code: str) -> dict[int, str]:
    return {tok.start[0]: tok.string.lstrip("#").strip()
            for tok in tokenize.generate_tokens(io.StringIO(code).readline)
            if tok.type == tokenize.COMMENT}


def _run(code: str) -> list[tuple[int, str, str]]:
    """Run the example statement by statement; for each ``print(...)  # comment`` line,
    (line number, what it printed, its comment)."""
    comments = _comments(code)
    namespace: dict = {}
    out = []
    for node in ast.parse(code).body:
        stmt = compile(ast.Module([node], []), "README.md", "exec")
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(stmt, namespace)
        is_print = (isinstance(node, ast.Expr) and isinstance(node.value, ast.Call)
                    and getattr(node.value.func, "id", "") == "print")
        if is_print:
            out.append((node.lineno, buf.getvalue().strip(), comments.get(node.lineno, "")))
    return out


def _half_unit(literal: str) -> float:
    """Half a unit of the last digit of a number as written (1.2e-4 -> 0.05e-4)."""
    d = Decimal(literal)
    return 0.5 * 10.0 ** d.as_tuple().exponent


@pytest.mark.parametrize("path, heading", EXAMPLES, ids=[f"{p} {h}" for p, h in EXAMPLES])
def test_example_comments_match_what_it_prints(path, heading):
    printed = _run(_example(path, heading))
    assert len(printed) >= 5, printed
    for line, shown, comment in printed:
        assert comment, f"{path} example line {line}: print without a comment saying what it shows"
        got = [float(x) for x in NUMBER.findall(shown)]
        if not got:  # a boolean or a name: the comment starts with exactly what is printed
            assert comment.split()[0].rstrip(":,") == shown, (line, shown, comment)
            continue
        expected = NUMBER.findall(comment)[: len(got)]
        assert len(expected) == len(got), f"line {line}: prints {shown!r}, comment {comment!r}"
        for g, e in zip(got, expected):
            assert abs(g - float(e)) <= _half_unit(e) * 1.0000001, (
                f"{path} example line {line}: printed {g!r}, comment says {e}: {comment!r}")


def test_readme_example_numbers_are_the_papers():
    namespace: dict = {}
    exec(compile(_example(), "README.md", "exec"), namespace)
    assert abs(namespace["flexure"].buckling_load(namespace["TABLE1"]) - 468) <= 0.5
    assert namespace["result"].feasible
    assert namespace["ti"].E == 113.8e9


def test_readme_commands_match_ci():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install . && cpm3prc reproduce" in readme
    assert 'pip install ".[test]" && pytest' in readme
    assert 'pip install --quiet ".[test]"' in ci and "\npytest" in ci


def test_readme_exit_codes_are_the_code():
    """The Command line section states the exit codes as cpm3prc.cli._common.EXIT_CODES has them."""
    from cpm3prc.cli._common import exit_codes_text

    section = (ROOT / "README.md").read_text().split("## Command line", 1)[1]
    assert f"exits {exit_codes_text()} (docs/errors.md)" in " ".join(section.split())
