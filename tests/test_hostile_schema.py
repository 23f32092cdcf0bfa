"""Issue 21, "design files as a schema" (cases 4, 11, 13): a design file is read as what it says,
or refused with a message naming what is wrong -- never read differently, never a traceback."""

import json
import os

import numpy as np
import pytest

from conftest import run_cli
from cpm3prc.design.designfile import MAX_BYTES, MAX_DEPTH, load_design_file, save_design_file
from cpm3prc.design.optimize import PSOSettings, optimize_many
from cpm3prc.design.problem import Problem
from cpm3prc.errors import ParameterError


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A design file of two short runs of the paper's problem, and its JSON."""
    problem = Problem()
    runs = optimize_many(problem, seeds=[0, 1], settings=PSOSettings(max_iter=60))
    path = tmp_path_factory.mktemp("hostile") / "d.json"
    save_design_file(path, runs, problem)
    return path, json.loads(path.read_text())


def _write(tmp_path, data, name="bad.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def _edited(data, **run0):
    data = json.loads(json.dumps(data))
    data["runs"][0].update(run0)
    return data


# --- case 4: read differently from what they say -----------------------------------------------

def test_case4_edited_design_block_is_refused_naming_the_difference(saved, tmp_path):
    _, data = saved
    design = dict(data["runs"][0]["design"], t=1.0e-3, E=200e9)
    path = _write(tmp_path, _edited(data, design=design))
    with pytest.raises(ParameterError, match=r"run 0: its stored \"design\" does not match") as exc:
        load_design_file(path)
    assert "t = 0.001 m stored" in str(exc.value) and "E = 200000000000.0 Pa stored" in str(exc.value)


@pytest.mark.parametrize("command", [["stage"], ["tolerance", "--samples", "10"]])
def test_case4_cli_refuses_the_edited_file_with_exit_2(saved, tmp_path, capsys, command):
    _, data = saved
    design = dict(data["runs"][0]["design"], t=1.0e-3)
    path = _write(tmp_path, _edited(data, design=design))
    code, out, err = run_cli([*command, "--design-file", str(path), "--run", "0", "--json"], capsys)
    assert code == 2
    assert "does not match its vector" in json.loads(out)["error"]["message"] and "Traceback" not in err


@pytest.mark.parametrize("field, value", [("t", True), ("a", "120"), ("cost", True), ("n_iter", 1.5),
                                          ("seed", -1), ("feasible", 1)])
def test_case4_bool_or_string_where_a_number_is_stored_is_refused(saved, tmp_path, field, value):
    _, data = saved
    path = _write(tmp_path, _edited(data, **{field: value}))
    with pytest.raises(ParameterError, match=rf"does not follow the design-file schema: runs\[0\]\.{field}"):
        load_design_file(path)


@pytest.mark.parametrize("version", [-5, True, "1", 1.0, None])
def test_case4_schema_version_must_be_a_whole_number_in_range(saved, tmp_path, version):
    _, data = saved
    path = _write(tmp_path, {**data, "schema_version": version})
    from cpm3prc.design.designfile import VERSION

    with pytest.raises(ParameterError, match=rf"schema_version .* a version is a whole number 0 \.\. {VERSION}"):
        load_design_file(path)


def test_case4_best_run_is_recomputed_not_read_from_stored_flags(saved, tmp_path):
    path0, data = saved
    f = load_design_file(path0)
    assert all(r.feasible for r in f.runs), "the fixture's runs are both feasible"
    # make run 0 violate the stiffness bound (a = 60 mm, l1 = 160 mm breaks l1 = a) but keep its
    # stored flags claiming "feasible, cost 0": the stored design block follows the vector
    problem = Problem.from_dict(data["problem"])
    x = [60.0, 160.0, data["runs"][0]["t"], data["runs"][0]["r"], data["runs"][0]["w"]]
    lie = _edited(data, a=x[0], l1=x[1], cost=0.0, feasible=True, max_violation=0.0,
                  design=problem.design(np.array(x)).model_dump(mode="json"))
    read = load_design_file(_write(tmp_path, lie))
    assert not read.runs[0].feasible and read.runs[0].cost > 0.0  # recomputed
    assert read.run() is read.runs[1]  # the honest run is the best


# --- case 13: no run ------------------------------------------------------------------------

def test_case13_no_run_is_a_clear_error(saved, tmp_path, capsys):
    _, data = saved
    path = _write(tmp_path, {**data, "runs": []})
    with pytest.raises(ParameterError, match=r"holds no run \(\"runs\": \[\]\)"):
        load_design_file(path)
    code, out, err = run_cli(["report", "--design-file", str(path), "--html", str(tmp_path / "r.html"),
                              "--no-figures", "--json"], capsys)
    assert code == 2 and "holds no run" in json.loads(out)["error"]["message"]
    assert "min() arg" not in err and "Traceback" not in err


# --- case 11: depth and size before parsing ----------------------------------------------------

def test_case11_deep_nesting_is_refused_before_parsing(tmp_path, capsys):
    path = tmp_path / "deep.json"
    path.write_text('{"runs": ' + "[" * 200_000 + "]" * 200_000 + "}")
    with pytest.raises(ParameterError, match=rf"nests 200001 deep: a design file nests at most {MAX_DEPTH}"):
        load_design_file(path)
    for command in (["stage"], ["cad", "--step", str(tmp_path / "s.step")], ["tolerance"], ["fe"]):
        code, out, err = run_cli([*command, "--design-file", str(path), "--json"], capsys)
        assert code == 2, command
        assert "nests 200001 deep" in json.loads(out)["error"]["message"] and "RecursionError" not in err


def test_case11_brackets_inside_strings_do_not_count(saved, tmp_path):
    _, data = saved
    deep_text = "[" * 1000
    path = _write(tmp_path, _edited(data, method=deep_text))  # legal JSON, nested 4 deep
    assert load_design_file(path).runs[0].method == deep_text


def test_case11_huge_file_is_refused_before_it_is_read(tmp_path, monkeypatch):
    path = tmp_path / "huge.json"
    with open(path, "wb") as fh:  # sparse: 2 GB on paper, no disk used
        fh.truncate(2 * 2**30)
    assert os.stat(path).st_size > MAX_BYTES
    import builtins

    real_open = builtins.open

    def no_read(file, *a, **k):
        if os.fspath(file) == os.fspath(path):
            pytest.fail("the huge file was opened for reading")
        return real_open(file, *a, **k)

    monkeypatch.setattr(builtins, "open", no_read)
    with pytest.raises(ParameterError, match=r"is 2048 MiB: larger than any design file \(at most 1024 MiB\)"):
        load_design_file(path)


def test_case11_a_fifo_is_not_read(tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match="is not a regular file"):
        load_design_file(fifo)  # would block forever if opened


def test_round_trip_still_reads_its_own_files(saved):
    path, data = saved
    f = load_design_file(path)
    assert [r.x for r in f.runs] == [tuple(r[n] for n in ("a", "l1", "t", "r", "w")) for r in data["runs"]]
    assert [r.cost for r in f.runs] == [r["cost"] for r in data["runs"]]  # recomputed = stored, for an honest file
