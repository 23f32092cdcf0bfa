"""The stage as a compliance network: one notch hinge's compliance (:mod:`.hinges`), the
network of rigid bodies and 6x6 springs (:mod:`.network`), the solid's bodies as frames of beams
(:mod:`.frames`), the network of the whole stage built on the solid (:mod:`.stage`) and its
screw-theory mobility (:mod:`.mobility`).

It imports the paper's models and :mod:`cpm3prc.solid` below it, nothing above
(tests/test_layers.py checks it).
"""
