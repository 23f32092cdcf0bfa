"""The design tool: the Section 7 problem (:mod:`.problem`), its adapters for scipy, pymoo and
pyswarms (:mod:`.adapters`), the particle-swarm optimiser (:mod:`.optimize`, one PSO engine;
the numba backend :mod:`._fast` compiles the same kernels), its run records (:mod:`.results`)
and the design file that saves them (:mod:`.designfile`), the Pareto front (:mod:`.pareto`),
sweeps (:mod:`.sweep`), tolerance studies (:mod:`.tolerance`) and the identification of the
mass model (:mod:`.identify`).

It imports every layer below it (the paper's models, :mod:`cpm3prc.solid`,
:mod:`cpm3prc.compliance`, :mod:`cpm3prc.fem`), nothing above: the reports, plots,
``reproduce`` and the CLI (tests/test_layers.py checks it).
"""
