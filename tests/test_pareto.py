"""cpm3prc.design.pareto: NSGA-II on Eq. 45's error against the first natural frequency (issue 11)."""

import numpy as np
import pytest

from cpm3prc import ParameterError
from cpm3prc.design import pareto
from cpm3prc.design.problem import Problem


@pytest.fixture(scope="module")
def result():
    return pareto.front(Problem(), seed=0)  # the defaults: 100 designs, 400 generations


@pytest.fixture(scope="module")
def optima():
    return pareto.single_objective_optima(Problem())


def test_end_points_match_the_single_objective_optima(result, optima):
    """The least-error end is the paper's optimum (Eq. 45 alone), the stiffest end the highest
    feasible frequency (eta f_mech = f_max / 15: 78.43 Hz); both within 1 %."""
    assert len(result) >= 20
    assert np.all(result.G <= 0) and np.all(result.X[:, 0] == result.X[:, 1])
    err, freq = result.column("error"), result.column("frequency")
    assert optima["error"][1] <= err.min() <= optima["error"][1] * 1.01, (err.min(), optima["error"][1])
    assert optima["frequency"][1] * 0.99 <= freq.max() <= optima["frequency"][1] * (1 + 1e-9)
    assert optima["frequency"][1] == pytest.approx(1000 / 15 / 0.85, rel=1e-6)
    # a front: error rises with frequency along it
    order = np.argsort(freq)
    assert np.all(np.diff(err[order]) >= -1e-12)
    ends = result.end_points()
    assert ends["error"][0] == pytest.approx(optima["error"][0][0], rel=0.1)


def test_frozen_save_load_and_pandas(result, tmp_path):
    with pytest.raises(ValueError):
        result.X[0, 0] = 1.0
    path = tmp_path / "front.json"
    result.save(path)
    back = pareto.ParetoResult.load(path)
    assert back == result and back.problem == result.problem
    df = result.to_pandas()
    assert list(df.columns[:7]) == ["a", "l1", "t", "r", "w", "error", "frequency"] and len(df) == len(result)
    assert "g_freq_low" in df and f"{len(result)} designs" in repr(result)


def test_pareto_front_marks_table2(result):
    from matplotlib.figure import Figure

    from cpm3prc import plot

    fig = plot.pareto_front(result, optima={"Eq. 45 optimum": result.end_points()["error"]})
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("Table 2" in s for s in labels) and any("Eq. 45 optimum" in s for s in labels)
    F, G = result.evaluate(result.X[:3])  # the marks' evaluation: the front's own designs give its F, G
    assert np.allclose(F, result.F[:3], rtol=1e-12, atol=0) and np.allclose(G, result.G[:3], rtol=1e-12, atol=1e-15)


def test_three_objectives_and_bad_input():
    r = pareto.front(Problem(), ("error", "frequency", "workspace"), pop_size=20, n_gen=10, seed=1)
    assert r.F.shape[1] == 3 and np.all(r.column("workspace") > 0)
    with pytest.raises(ParameterError, match="objectives"):
        pareto.front(Problem(), ("error", "mass"))
    with pytest.raises(ParameterError, match="pop_size"):
        pareto.front(Problem(), pop_size=1)
    with pytest.raises(ParameterError, match="not in this front"):
        r.column("cost")


def test_cli_pareto(capsys, tmp_path):
    import json

    from cpm3prc.cli import main

    out = tmp_path / "front.json"
    assert main(["pareto", "--json", "--pop-size", "20", "--generations", "10", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["objectives"] == ["error", "frequency"] and data["model"] == "paper" and data["X"]
    assert len(pareto.ParetoResult.load(out)) == len(data["X"])
    assert main(["pareto", "--model", "geometric", "--pop-size", "20", "--generations", "5"]) == 0
    assert "model 'geometric'" in capsys.readouterr().out


def test_progress_callback_counts_the_generations():
    from cpm3prc.design.pareto import front
    from cpm3prc.design.problem import Problem

    seen = []
    front(Problem(), pop_size=20, n_gen=5, seed=0, progress=seen.append)
    assert seen == [1, 2, 3, 4, 5]
