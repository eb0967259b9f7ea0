"""What the solver minimises: bodies and energy terms assembled into one state.

The state x (um) stacks the displacements of all bodies. An
:class:`Assembly` sums the bodies' strain energies and the terms' potentials
(pressure, contact) into E(x) (fJ) with its gradient (nN) and Hessian; a
:class:`Problem` adds the load path (prescribed values and loads as functions
of the load factor t), linear constraints and an optional augmented-Lagrangian
:class:`Augmentation`. :mod:`nucdeform.mechanics.solver` minimises it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np
import scipy.sparse as sp

from .bodies import ElasticBody

__all__ = ["Term", "Assembly", "LinearConstraint", "Augmentation", "Problem"]


class Term(Protocol):
    """An energy term acting on some bodies (pressure potential, contact...)."""

    bodies: tuple[ElasticBody, ...]

    def energy(self, *u: np.ndarray) -> float: ...

    def gradient(self, *u: np.ndarray) -> list[np.ndarray]: ...

    def hessian(self, *u: np.ndarray) -> list[list[sp.spmatrix]]: ...


# choices of dofs whose restricted tangent pattern is kept (all dofs, the free ones, and
# room for a sub-problem's)
PATTERNS_KEPT = 3


class Assembly:
    """Bodies stacked into one state vector, plus energy terms coupling them."""

    def __init__(self, bodies: Sequence[ElasticBody], terms: Sequence[Term] = ()):
        self.bodies = list(bodies)
        self.terms = list(terms)
        sizes = [b.ndof for b in self.bodies]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.ndof = int(self.offsets[-1])
        # the bodies' tangent pattern restricted to the last choices of dofs (_bodies_pattern):
        # a load step asks for all dofs (the predictor) and then for the free ones (Newton)
        self._pattern_cache: dict[bytes, tuple] = {}

    def index(self, body: ElasticBody) -> int:
        for i, b in enumerate(self.bodies):
            if b is body:
                return i
        raise KeyError(f"body {body.mesh.name!r} is not part of this assembly")

    def slice(self, body: ElasticBody) -> slice:
        i = self.index(body)
        return slice(self.offsets[i], self.offsets[i + 1])

    def split(self, x: np.ndarray) -> list[np.ndarray]:
        return [x[self.offsets[i] : self.offsets[i + 1]] for i in range(len(self.bodies))]

    def term_states(self, term: Term, x: np.ndarray) -> list[np.ndarray]:
        """The displacements of ``term``'s bodies in the stacked state ``x``, in its order."""
        return [x[self.slice(b)] for b in term.bodies]

    def body_energies(self, x: np.ndarray) -> list[float]:
        return [b.energy(u) for b, u in zip(self.bodies, self.split(x))]

    def energy(self, x: np.ndarray) -> float:
        total = sum(self.body_energies(x))
        if not np.isfinite(total):
            return np.inf
        return float(total + sum(t.energy(*self.term_states(t, x)) for t in self.terms))

    def internal_force(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([b.gradient(u) for b, u in zip(self.bodies, self.split(x))])

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return self.gradient_and_internal_force(x)[0]

    def gradient_and_internal_force(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dE/dx and the bodies' internal forces alone (one assembly of each body)."""
        internal = self.internal_force(x)
        g = internal.copy()
        for t in self.terms:
            for b, gb in zip(t.bodies, t.gradient(*self.term_states(t, x))):
                g[self.slice(b)] += gb
        return g, internal

    def hessian(self, x: np.ndarray, dofs: np.ndarray | None = None) -> sp.csr_matrix:
        """d2E/dx2: the bodies' tangents scattered into their fixed pattern, plus every
        term's entries (a term with ``hessian_triplets`` gives them directly; others give
        blocks per pair of bodies); with ``dofs``, only its rows and columns, in that order."""
        dofs = np.arange(self.ndof) if dofs is None else np.asarray(dofs)
        slots, indices, indptr = self._bodies_pattern(dofs)
        data = np.concatenate([b.tangent_data(u) for b, u in zip(self.bodies, self.split(x))])
        kept = slots >= 0
        n = len(dofs)
        bodies = sp.csr_matrix(
            (np.bincount(slots[kept], weights=data[kept], minlength=len(indices)), indices, indptr), shape=(n, n)
        )
        rows, cols, values = [], [], []
        for t in self.terms:
            if hasattr(t, "hessian_triplets"):
                local_rows, local_cols, local_values = t.hessian_triplets(*self.term_states(t, x))
                to_global = np.concatenate([np.arange(self.slice(b).start, self.slice(b).stop) for b in t.bodies])
                rows.append(to_global[local_rows])
                cols.append(to_global[local_cols])
                values.append(local_values)
                continue
            idx = [self.index(b) for b in t.bodies]
            for bi, row in zip(idx, t.hessian(*self.term_states(t, x))):
                for bj, block in zip(idx, row):
                    block = block.tocoo()
                    rows.append(block.row + self.offsets[bi])
                    cols.append(block.col + self.offsets[bj])
                    values.append(block.data)
        if not rows:
            return bodies
        position = self._positions(dofs)
        rows, cols = position[np.concatenate(rows)], position[np.concatenate(cols)]
        kept = (rows >= 0) & (cols >= 0)
        terms = sp.coo_matrix((np.concatenate(values)[kept], (rows[kept], cols[kept])), shape=(n, n)).tocsr()
        return bodies + terms

    def _positions(self, dofs: np.ndarray) -> np.ndarray:
        """Each global dof's place in ``dofs`` (-1: not in it)."""
        position = np.full(self.ndof, -1)
        position[dofs] = np.arange(len(dofs))
        return position

    def _bodies_pattern(self, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The bodies' tangents restricted to ``dofs``: the CSR slot of each entry of their
        stacked data (-1: dropped), and the pattern's indices and indptr. Computed once per
        choice of dofs (the bodies' patterns are fixed)."""
        key = dofs.tobytes()
        if key in self._pattern_cache:
            return self._pattern_cache[key]
        position = self._positions(dofs)
        rows, cols = [], []
        for b, offset in zip(self.bodies, self.offsets):
            indptr, indices = b.tangent_pattern()
            rows.append(position[offset + np.repeat(np.arange(b.ndof), np.diff(indptr))])
            cols.append(position[offset + indices])
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        kept = (rows >= 0) & (cols >= 0)
        n = len(dofs)
        pattern = sp.csr_matrix((np.ones(kept.sum()), (rows[kept], cols[kept])), shape=(n, n))
        pattern.sum_duplicates()
        pattern.sort_indices()
        slots = np.full(len(rows), -1)
        # CSR slot of (row, col): indptr[row] + the rank of col within its row
        ordered = np.lexsort((cols[kept], rows[kept]))
        slots_kept = np.empty(kept.sum(), dtype=int)
        slots_kept[ordered] = np.arange(kept.sum())  # one entry per (row, col): the bodies do not overlap
        slots[kept] = slots_kept
        value = (slots, pattern.indices, pattern.indptr)
        if len(self._pattern_cache) >= PATTERNS_KEPT:
            self._pattern_cache.pop(next(iter(self._pattern_cache)))  # the oldest
        self._pattern_cache[key] = value
        return value

    def admissible(self, x: np.ndarray) -> bool:
        return all(b.min_jacobian(u) > 0 for b, u in zip(self.bodies, self.split(x)))


@dataclass
class LinearConstraint:
    """sum_i weights_i x[dofs_i] = value(t); its multiplier is the constraint force (nN)."""

    name: str
    dofs: np.ndarray
    weights: np.ndarray
    value: Callable[[float], float] = lambda t: 0.0


@dataclass
class Augmentation:
    """Augmented-Lagrangian updates of a penalty term at the end of a load path.

    ``violation(x)`` is the largest constraint violation (um) of state x
    (for contact: a penetration, or a gap where a pressure is carried);
    ``update(x)`` moves the term's multipliers to the forces it carries at x.
    After each update the state is re-solved at the same load, until the
    violation is at most ``tolerance_um``. Where an update does not cut the
    violation to a quarter (the penalty is soft against the bodies, so the
    Uzawa iteration contracts slowly), ``stiffen()`` first raises the penalty.
    Where the re-solve after an update fails (a large jump of the contact
    forces), the update is undone and made again relaxed, by 1/2, 1/4, 1/8.
    A problem may carry several (the contact's, the cavity volume's): each
    re-solve follows an update of all of them, until each meets its tolerance;
    ``name`` tells them apart in the solver's record.
    """

    violation: Callable[[np.ndarray], float]
    update: Callable[..., None]  # update(x, relaxation=1.0)
    tolerance_um: float
    max_updates: int
    stiffen: Callable[[], None] = lambda: None
    undo: Callable[[], None] = lambda: None
    name: str = "contact"


CONTACT_STEPS = ("damped", "whole")


@dataclass
class Problem:
    """What to minimise and under which conditions, as functions of the load factor t.

    ``set_load(t)`` updates loads and growth inside the assembly's bodies and
    terms; ``prescribed(t)`` returns the values of ``fixed_dofs``.
    ``contact_steps``: how the active-set iteration of exact contact multipliers steps
    (:func:`~.active_set.active_set_newton`): ``"damped"`` by a line search on its merit
    function, or ``"whole"`` (the plain semi-smooth Newton, which lets the active set
    follow the load); the model that builds the problem chooses, by measurement.
    """

    assembly: Assembly
    fixed_dofs: np.ndarray
    prescribed: Callable[[float], np.ndarray]
    set_load: Callable[[float], None] = lambda t: None
    constraints: list[LinearConstraint] = field(default_factory=list)
    augmentation: Augmentation | Sequence[Augmentation] | None = None
    contact_steps: str = "damped"

    def __post_init__(self) -> None:
        if self.contact_steps not in CONTACT_STEPS:
            raise ValueError(f"contact_steps must be one of {CONTACT_STEPS}, got {self.contact_steps!r}")
        self.fixed_dofs = np.asarray(self.fixed_dofs, dtype=int)
        mask = np.ones(self.assembly.ndof, dtype=bool)
        mask[self.fixed_dofs] = False
        self.free_dofs = np.flatnonzero(mask)

    @property
    def augmentations(self) -> list[Augmentation]:
        """The augmentations, as a list (empty without one)."""
        if self.augmentation is None:
            return []
        if isinstance(self.augmentation, Augmentation):
            return [self.augmentation]
        return list(self.augmentation)

    def constraint_matrix(self) -> sp.csr_matrix:
        """Constraints restricted to the free dofs, shape (m, n_free)."""
        position = -np.ones(self.assembly.ndof, dtype=int)
        position[self.free_dofs] = np.arange(len(self.free_dofs))
        rows, cols, vals = [], [], []
        for k, c in enumerate(self.constraints):
            p = position[c.dofs]
            if np.any(p < 0):
                raise ValueError(f"constraint {c.name!r} acts on a prescribed dof")
            rows += [k] * len(p)
            cols += list(p)
            vals += list(c.weights)
        return sp.csr_matrix((vals, (rows, cols)), shape=(len(self.constraints), len(self.free_dofs)))
