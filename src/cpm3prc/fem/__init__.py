"""Finite-element checks: the 2D plane model of one notch hinge (:mod:`.hinge2d`) and the 3D
solid FE of one hinge and of the whole stage (gmsh, scikit-fem; extra ``[fe]``).

It imports the paper's models, :mod:`cpm3prc.solid` and :mod:`cpm3prc.compliance` below it,
nothing above (tests/test_layers.py checks it).
"""
