"""cpm3prc speed, memory and scale benchmarks: one command, one table.

    python benchmarks/run.py           # full run (~2-4 min on 2 cores)
    python benchmarks/run.py --quick   # smoke run (~20 s), smaller sizes

Every row is measured in this one run, so the ratios compare like with like on
the same (possibly noisy, shared) machine.  Times are wall-clock best-of-N
(time.perf_counter) unless said otherwise.
"""

from __future__ import annotations

import argparse
import platform
import time
import tracemalloc

import numpy as np

from cpm3prc import TABLE2
from cpm3prc.design import tolerance as T
from cpm3prc.design.adapters import quiet_pyswarms
from cpm3prc.design.optimize import PSOSettings, _swarms, optimize, optimize_many  # noqa: I001
from cpm3prc.design.problem import Problem


def best_of(fn, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def machine() -> str:
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os

    return f"{os.cpu_count()} cpus, {cpu}, Python {platform.python_version()}, numpy {np.__version__}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    args = ap.parse_args(argv)
    q = args.quick
    rows = []

    def row(what, value, target, note=""):
        rows.append((what, value, target, note))
        print(f"  {what}: {value}", flush=True)

    problem = Problem()
    lo, hi = problem.bounds_mm
    rng = np.random.default_rng(0)

    # 1. Problem.evaluate throughput vs a per-design loop -------------------------------------
    n = 100_000 if q else 1_000_000
    X = lo + rng.random((n, 5)) * (hi - lo)
    t_vec, _ = best_of(lambda: problem.evaluate(X), 3)
    n_loop = 300 if q else 3_000
    def loop():
        for i in range(n_loop):
            problem.evaluate(X[i : i + 1])
    t_loop, _ = best_of(loop, 2)
    rate_vec, rate_loop = n / t_vec, n_loop / t_loop
    row(f"Problem.evaluate, {n:.0e} designs", f"{rate_vec:.3g} designs/s", ">= 3e6/s")
    row("per-design Python loop (evaluate of 1 row)", f"{rate_loop:.3g} designs/s", "",
        f"{n_loop} designs timed, extrapolated to {n:.0e}: {n / rate_loop:.1f} s")
    row("batched / loop", f"{rate_vec / rate_loop:.0f}x", ">= 100x")

    # 2. one PSO iteration (default numpy path) vs pyswarms' own GlobalBestPSO iteration ----------
    # Both with 40 particles in 5-D; GlobalBestPSO minimises a sphere (its cost is ~3 us of the
    # iteration).  Interleaved repeats, best of each, so that both see the same machine load.
    iters = 300 if q else 1000
    fixed = PSOSettings(max_iter=iters, window=iters)  # window = max_iter: the stop rule never fires
    sphere = lambda u: np.sum((u - 0.5) ** 2, axis=1)  # noqa: E731
    with quiet_pyswarms():
        from pyswarms.single import GlobalBestPSO

    def gbest_run():
        with quiet_pyswarms():
            opt = GlobalBestPSO(40, 5, options={"c1": 2.0, "c2": 2.0, "w": 0.9}, bounds=(np.zeros(5), np.ones(5)))
        t0 = time.perf_counter()
        opt.optimize(sphere, iters, verbose=False)
        return time.perf_counter() - t0

    def ours_run():
        t0 = time.perf_counter()
        r = optimize(problem, seed=0, settings=fixed, progress=False)
        assert r.n_iter == iters
        return time.perf_counter() - t0

    t_gb, t_pso = np.inf, np.inf
    for _ in range(3 if q else 7):
        t_gb, t_pso = min(t_gb, gbest_run()), min(t_pso, ours_run())
    t_engine, _ = best_of(lambda: _swarms(sphere, 5, fixed, [0]), 3)
    row(f"one PSO iteration, Section 7 problem (numpy, {iters} it.)", f"{t_pso / iters * 1e6:.0f} us", "",
        "optimize(): the PSO engine + Problem.unit_fitness, whole run incl. setup / iterations")
    row("pyswarms GlobalBestPSO iteration, 5-D sphere, 40 particles", f"{t_gb / iters * 1e6:.0f} us", "")
    row("PSO iteration / GlobalBestPSO iteration", f"{t_pso / t_gb:.2f}x", "<= 1.5x", "numpy backend")
    row("cpm3prc's PSO engine on the sphere, one swarm", f"{t_engine / iters * 1e6:.0f} us", "",
        "optimize._swarms: pyswarms' operators written out (bit-identical), the loop's own cost")
    try:
        from cpm3prc.design import _fast

        t0 = time.perf_counter()
        _fast.evaluator(problem)(np.array([[120.0, 120.0, 1.19, 2.975, 10.0]]))  # compile once
        t_jit = time.perf_counter() - t0
        t_nb, res_nb = best_of(
            lambda: optimize(problem, seed=0, settings=fixed, progress=False, backend="numba"), 3
        )
        assert res_nb.n_iter == iters
        row(f"one PSO run, {iters} iterations, backend='numba'", f"{t_nb:.2f} s", "",
            f"compiled once beforehand in {t_jit:.1f} s (pip install cpm3prc[fast])")
        row("PSO iteration (numba) / GlobalBestPSO iteration", f"{t_nb / t_gb:.2f}x", "")
    except ImportError:
        row("PSO (numba) / GlobalBestPSO", "numba not installed", "", "pip install cpm3prc[fast]")

    # 3. the 10-run protocol: sequential vs batched -----------------------------------------
    settings = PSOSettings(max_iter=300) if q else PSOSettings()
    t0 = time.perf_counter()
    seq = [optimize(problem, seed=s, settings=settings, progress=False) for s in range(10)]
    t_seq = time.perf_counter() - t0
    t0 = time.perf_counter()
    many = optimize_many(problem, range(10), settings=settings)
    t_many = time.perf_counter() - t0
    same = all(a.x == b.x and a.history == b.history for a, b in zip(seq, many))
    row("10-run protocol, sequential optimize()", f"{t_seq:.2f} s", "",
        f"{sum(r.n_iter for r in seq)} iterations in all")
    row("10-run protocol, optimize_many (one evaluate per iteration)", f"{t_many:.2f} s", "",
        f"bit-identical per seed: {same}")
    row("batched / sequential", f"{t_many / t_seq:.2f}x", "<= 0.7x")

    # 4. Monte Carlo: samples/s and peak memory ------------------------------------------------
    for ns in ((100_000, 1_000_000) if q else (1_000_000, 10_000_000)):
        tracemalloc.start()
        t0 = time.perf_counter()
        T.study(TABLE2, {"t": T.plus_minus(0.01e-3)}, samples=ns, seed=0)
        dt = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        row(f"Monte Carlo t +- 0.01 mm, {ns:.0e} samples (numpy)", f"{ns / dt:.3g} samples/s", ">= 2e6/s",
            f"{dt:.2f} s incl. 2 passes; peak traced memory {peak / 2**20:.0f} MB (target <= 300 MB at 1e7)")
    try:
        import dask

        ns = 100_000 if q else 1_000_000
        with dask.config.set(scheduler="threads"):
            dt, _ = best_of(lambda: T.study(TABLE2, {"t": T.plus_minus(0.01e-3)}, samples=ns, seed=0,
                                            backend="dask"), 1)
        row(f"Monte Carlo {ns:.0e} samples, backend='dask' (threads)", f"{ns / dt:.3g} samples/s", "")
    except ImportError:
        row("Monte Carlo, dask backend", "skipped (pip install cpm3prc[dask])", "")

    # 5. chunked and dask paths vs the numpy path ---------------------------------------------
    tol = {"t": T.Normal(0.004e-3), "w": T.Uniform(0.02e-3)}
    ref = T.study(TABLE2, tol, samples=100_000, seed=0, chunk_size=100_000)
    chk = T.study(TABLE2, tol, samples=100_000, seed=0, chunk_size=3_001)
    def rel(a, b):
        worst = 0.0
        for o, s in a.stats.items():
            u = b.stats[o]
            vals = [(getattr(s, k), getattr(u, k)) for k in ("mean", "std", "min", "max")]
            vals += [(v, u.percentiles[p]) for p, v in s.percentiles.items()]
            worst = max(worst, max(abs(x - y) / abs(s.mean) for x, y in vals))
        return worst
    row("tolerance chunked (3001) vs unchunked, max rel. diff", f"{rel(ref, chk):.1e}", "<= 1e-12")
    try:
        import dask

        with dask.config.set(scheduler="threads"):
            dsk = T.study(TABLE2, tol, samples=100_000, seed=0, chunk_size=3_001, backend="dask")
        row("tolerance dask vs numpy, max rel. diff", f"{rel(chk, dsk):.1e}", "<= 1e-12")
    except ImportError:
        pass

    # 6. one Pareto run (NSGA-II, the defaults of cpm3prc.design.pareto.front) ------------------------
    try:
        from cpm3prc.design import pareto

        for model in ("paper", "geometric"):
            t0 = time.perf_counter()
            fr = pareto.front(Problem(model=model), pop_size=100, n_gen=100 if q else 400, seed=0)
            dt = time.perf_counter() - t0
            row(f"one pareto run, model={model!r} ({fr.pop_size} x {fr.n_gen})", f"{dt:.1f} s", "<= 30 s",
                f"{len(fr)} front designs")
    except ImportError:
        row("one pareto run", "skipped (pip install cpm3prc[moo])", "<= 30 s")

    print(f"\nmachine: {machine()}\n")
    head = ("measurement", "result", "target", "note")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(3)]
    print(" | ".join(h.ljust(w) for h, w in zip(head, widths + [0])))
    print("-|-".join("-" * w for w in widths + [4]))
    for r in rows:
        print(" | ".join(str(c).ljust(w) for c, w in zip(r, widths + [0])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
