"""The stage as a solid: the parametric geometry (layout, parts, build, masses, checks),
its CAD export (STEP, DXF) and its OpenCASCADE model.

The second layer of the design tool: it imports only the paper's models and the parameters
above it (``cpm3prc.params``, ``cpm3prc.units`` ...), never the compliance network, the FE or
the design problem (tests/test_layers.py checks it).
"""
