"""The README's example is executed, and its two commands are the ones CI runs."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_readme_example_runs_and_reproduces_paper_numbers():
    text = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    assert abs(namespace["flexure"].buckling_load(namespace["TABLE1"]) - 468) <= 0.5
    assert namespace["result"].feasible


def test_readme_commands_match_ci():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install . && cpm3prc reproduce" in readme
    assert 'pip install ".[test]" && pytest' in readme
    assert 'pip install --quiet ".[test]"' in ci and "\npytest" in ci
