"""Every docstring example of the installed package runs and gives its printed result.

Run through doctest on the imported modules (not pytest's --doctest-modules on src/), so
it checks whatever cpm3prc is installed, editable or not.
"""

import doctest
import importlib
import pkgutil

import pytest

import cpm3prc

#: Every module of the package, its sub-packages' too (solid, compliance, fem, design, plot, cli).
MODULES = sorted(m.name for m in pkgutil.walk_packages(cpm3prc.__path__, "cpm3prc.") if m.name != "cpm3prc.__main__")
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=FLAGS, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples failed in {name}"


def test_the_formula_modules_have_examples():
    """The paper-number examples in the formula docstrings, and those of the design tool's
    packages, are really collected (the sub-packages' were missed once, after issue 17's move)."""
    attempted = {
        name: doctest.testmod(importlib.import_module(name), optionflags=FLAGS, report=False).attempted
        for name in ("cpm3prc.flexure", "cpm3prc.statics", "cpm3prc.kinematics", "cpm3prc.dynamics",
                     "cpm3prc.compliance.hinges", "cpm3prc.compliance.stage", "cpm3prc.design.sweep",
                     "cpm3prc.design.tolerance", "cpm3prc.solid.construction")
    }
    assert all(n > 0 for n in attempted.values()), attempted
