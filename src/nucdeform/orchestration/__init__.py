"""The orchestration layer: every driver of a scenario, and the result object it returns.

- :mod:`.engulfment`: the fully engulfed state, coupled (the growth path) or by the
  paper's segregated method (:func:`~.engulfment.run_method` dispatches on the method),
  and the mesh check;
- :mod:`.results`: the result objects of the engulfed state, and a folder read back;
- :mod:`.path`: the engulfment path (the nucleus moved along the tube), its result;
- :mod:`.kinetics`: the time course along a push-in path, computed or read from a folder;
- :mod:`.sweeps`: grids of parameters, resumable, on a process pool or Dask;
- :mod:`.fitting`: E_s (and nu_s) from observed shapes;
- :mod:`.reproduce`: the paper's figures and report.

Imports from :mod:`nucdeform.io`, :mod:`nucdeform.model`, :mod:`nucdeform.kinetics` and
below; :mod:`nucdeform.io` only reads and writes.
"""
