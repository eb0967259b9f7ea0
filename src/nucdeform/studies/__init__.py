"""Studies made of many solves: parameter sweeps (:mod:`.sweeps`), fits of the
modulus to observed shapes (:mod:`.fitting`), the paper's reference values
(:mod:`.reference`) and the reproduction of its figures (:mod:`.reproduce`).

Imports from :mod:`nucdeform.io`, :mod:`nucdeform.model` and below.
"""
