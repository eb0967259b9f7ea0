"""The finite-element mechanics, knowing nothing of nuclei or actin.

Axisymmetric quadratic meshes (:mod:`.geometry`), the neo-Hookean law
(:mod:`.materials`), elastic bodies on FElupe (:mod:`.bodies`), follower
pressure (:mod:`.loads`), frictionless augmented-Lagrangian contact
(:mod:`.contact`), the assembled problem (:mod:`.problem`) and its
minimisation by Newton's method with load stepping (:mod:`.solver`).

Imports flow one way: geometry <- materials <- bodies <- loads, problem <-
contact, solver. Nothing here imports from the layers above
(:mod:`nucdeform.model`, :mod:`nucdeform.io`, :mod:`nucdeform.orchestration`).
"""
