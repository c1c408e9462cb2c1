"""What was measured of one run, and the simulation truth kept apart from it.

- :class:`Bundle`: the measurements of one pass (or one recording): sensor records, odometry, axle
  events and the asset metadata an operator publishes. The damage methods and the pipelines receive
  bundles, and a bundle has no field that leads to the simulation truth, so a method cannot read it.
- :class:`BundleWithTruth`: a bundle and the :class:`~shm.meta.Truth` behind it, side by side. The
  simulator makes them (:func:`simulator.run.simulate_pass_with_truth`), the writers record the truth
  as its own channel and :func:`shm.io.read_bundles_with_truth` reads it back; validation code unwraps
  ``.bundle`` before it calls a method and keeps ``.truth`` to score the answer.

Both are frozen, and so is what they hold: ``Bundle.records`` is a read-only mapping over a copy of the
one it was built from, so adding, replacing or deleting a record raises ``TypeError``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from typing import Any

from shm.meta import AxleEvent, BridgeInfo, Odometry, TrainInfo, Truth
from shm.record import Record

__all__ = ["Bundle", "BundleWithTruth"]


class _Records(Mapping[str, Record]):
    """Read-only ``{sensor name: Record}`` over a private copy (picklable, unlike ``MappingProxyType``:
    validation scripts cache simulated bundles with :mod:`pickle`)."""

    __slots__ = ("_items",)

    def __init__(self, records: Mapping[str, Record]) -> None:
        self._items: dict[str, Record] = dict(records)

    def __getitem__(self, name: str) -> Record:
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __repr__(self) -> str:
        return repr(self._items)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Records, (self._items,))


@dataclass(frozen=True)
class Bundle:
    """Records, odometry, axle events and asset metadata of one pass (or one recording).

    Parameters
    ----------
    records
        Bridge- and vehicle-mounted sensor channels, keyed by sensor name. Kept as a read-only mapping
        over a copy: changing the mapping passed in does not change the bundle, and the bundle's own
        cannot be changed.
    odometry
        Train position and speed.
    axle_events
        Axle-counter events, in time order.
    bridge, train
        Asset-register metadata.
    """

    records: Mapping[str, Record]
    odometry: Odometry | None
    axle_events: tuple[AxleEvent, ...]
    bridge: BridgeInfo
    train: TrainInfo | None

    def __post_init__(self) -> None:
        # the one normalisation of a frozen field, at construction: a dict given by the caller is copied
        # behind a read-only view, so "frozen" holds for the records too
        object.__setattr__(self, "records", _Records(self.records))

    def __setstate__(self, state: dict[str, Any]) -> None:
        # through __init__, so a bundle pickled before the records were read-only (a dict, and a ``truth``
        # field) loads as a measurements-only bundle with read-only records
        self.__init__(**{f.name: state[f.name] for f in fields(self)})  # type: ignore[misc]

    def record(self, name: str) -> Record:
        """The record of sensor ``name``; ``KeyError`` names the available sensors."""
        try:
            return self.records[name]
        except KeyError:
            raise KeyError(f"no sensor {name!r}; available: {', '.join(sorted(self.records))}") from None


@dataclass(frozen=True)
class BundleWithTruth:
    """A bundle and the simulation truth behind it, in separate fields.

    Parameters
    ----------
    bundle
        The measurements: what a damage method or a pipeline stage is given.
    truth
        Scenario, seed, active damage and operational values of the pass, or ``None`` for measured data
        (a recording without a truth channel).
    """

    bundle: Bundle
    truth: Truth | None
