"""What happened along a load path, as data: a frozen :class:`Event` of an :class:`EventKind`.

An event is made once, where it happens (the solver's relaxation past a limit point, the
model's watch on the nucleus's fit in the tube, the engulfment path's jumps), and is
never changed afterwards; results hold events, and their files write
:meth:`Event.to_dict`. The kinds:

- ``snap``: past a limit point the state settled on another branch (the path goes on);
- ``hard_step``: it settled on the same branch after a relaxation (the path goes on);
- ``instability``: the state lost stability and found no equilibrium it could reach
  (the path stops; the last converged state is kept);
- ``does_not_fit``: the nucleus grew longer than the tube (the path stops);
- ``failure``: no equilibrium, without a loss of stability (a numerical failure).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["EventKind", "Event"]


class EventKind(str, enum.Enum):
    """The kinds of event; a str, so that ``event.kind == "snap"`` reads as the files do."""

    SNAP = "snap"
    HARD_STEP = "hard_step"
    INSTABILITY = "instability"
    DOES_NOT_FIT = "does_not_fit"
    FAILURE = "failure"

    def __str__(self) -> str:
        return self.value

    @property
    def stops_the_path(self) -> bool:
        """An instability, a nucleus longer than the tube, or a failure: no full engulfment."""
        return self in (EventKind.INSTABILITY, EventKind.DOES_NOT_FIT, EventKind.FAILURE)


@dataclass(frozen=True)
class Event:
    """One event: its ``kind`` and ``message``, where (load factors, or for the engulfment
    path the nucleus's positions; the body and the deformed (r, z) of the node that moved
    most) and how much (the largest move, the elastic energy change), the Newton work it
    took, its ``cause`` where the kind has several, and any further numbers in ``details``
    (units in their names).

    Examples
    --------
    >>> e = Event(EventKind.SNAP, "snap at load factor 0.5", load_factor_before=0.5, largest_jump_um=0.2)
    >>> e.kind == "snap", e.to_dict()["kind"], e.to_dict()["largest_jump_um"]
    (True, 'snap', 0.2)
    """

    kind: EventKind
    message: str
    load_factor_before: float | None = None
    load_factor_after: float | None = None
    body: str = ""
    where_r_um: float | None = None
    where_z_um: float | None = None
    largest_jump_um: float | None = None
    energy_change_fJ: float | None = None
    iterations: int = 0
    indefinite_iterations: int = 0
    cause: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", EventKind(self.kind))
        object.__setattr__(self, "details", dict(self.details))

    def __getitem__(self, name: str) -> Any:
        """A field or a detail by name, as in the record :meth:`to_dict` writes."""
        record = self.to_dict()
        if name not in record:
            raise KeyError(f"{self.kind} event has no {name!r}; it has {', '.join(record)}")
        return record[name]

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> "Event":
        """The event a record of :meth:`to_dict` describes (a result file read back)."""
        own = {f: record[f] for f in cls.__dataclass_fields__ if f in record and f != "details"}
        details = {k: v for k, v in record.items() if k not in cls.__dataclass_fields__}
        if own.get("kind") not in EventKind._value2member_map_:  # an earlier release's path snap: its kind was how
            own["cause"], own["kind"] = str(own.get("kind", "")), EventKind.SNAP
        return cls(**own, details=details)

    def to_dict(self) -> dict[str, Any]:
        """The record result files hold: the kind as its name, the fields that are set, and
        the details beside them."""
        record: dict[str, Any] = {"kind": self.kind.value, "message": self.message}
        for name in ("load_factor_before", "load_factor_after", "where_r_um", "where_z_um", "largest_jump_um",
                     "energy_change_fJ"):  # fmt: skip
            value = getattr(self, name)
            if value is not None:
                record[name] = float(value)
        if self.body:
            record["body"] = self.body
        if self.cause:
            record["cause"] = self.cause
        record["iterations"] = int(self.iterations)
        record["indefinite_iterations"] = int(self.indefinite_iterations)
        return {**record, **self.details}
