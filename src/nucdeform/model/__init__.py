"""The model of the paper on top of the mechanics.

The validated parameters (:mod:`.parameters`), the registry of reported
quantities with their units (:mod:`.quantities`), the fully engulfed state by
the shrink-fit growth path (:mod:`.engulfment`), the quantities of a state
(:mod:`.analysis`), the paper's segregated contact-ellipsoid method
(:mod:`.segregated`) and the paper's reference values (:mod:`.reference`). The
scenarios that run them (the engulfment path among them) are in
:mod:`nucdeform.orchestration`.

Imports only from :mod:`nucdeform.mechanics` and :mod:`nucdeform.validation`.
"""
