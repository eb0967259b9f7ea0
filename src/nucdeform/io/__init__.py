"""Results in memory and on disk: result folders (:mod:`.results`), the fields of
a state in (r, z) (:mod:`.fields`) and the figures (:mod:`.figures`).

Imports from :mod:`nucdeform.model` and below; matplotlib is imported by
:mod:`.figures` only.
"""
