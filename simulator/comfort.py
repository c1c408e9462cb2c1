"""Passenger comfort of EN 1990 A2.4.4.3 from the accelerations of a seat: under it and at the passenger.

EN 1990 A2.4.4.3 rates comfort by ``b_v``, the peak vertical acceleration *of the car body* inside the coach
(Table A2.9, :func:`simulator.eurocode.comfort_level`). A seat model (:mod:`simulator.vehicles.seats`) gives
two figures: the floor under the seat (``seatK_floor``: the car body at the seat's position, which is
``b_v``) and the passenger on the seat (``seatK``: the body's motion filtered by the seat, what the passenger
feels; Jorge et al. 2014 report this one against the same limits). :func:`seat_comfort` gives both, and the
level of each; the code's level is the floor's.

References
----------
.. [1] EN 1990:2002/A1:2005, Annex A2, A2.4.4.3 and Table A2.9.
.. [2] Jorge, P., Neves, S., Calçada, R., Delgado, R. (2014). Dynamic behaviour of a railway viaduct with a
   precast deck under traffic loads. Bauhaus Summer School in Forecast Engineering, Weimar.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from simulator.eurocode import ComfortLevel, comfort_level

__all__ = ["SeatComfort", "seat_comfort"]


@dataclass(frozen=True)
class SeatComfort:
    """Peak accelerations of one or more seats and their EN 1990 Table A2.9 levels.

    Attributes
    ----------
    floor_peak_mps2
        Largest |acceleration| of the car-body floor under the seats, m/s² (``b_v`` of EN 1990 A2.4.4.3).
    passenger_peak_mps2
        Largest |acceleration| of the passengers, m/s².
    level
        Comfort level of ``floor_peak_mps2``: the code's level (b_v is the car-body acceleration).
    passenger_level
        The Table A2.9 level the passenger figure would have (as Jorge et al. 2014 rate it), for comparison.
    """

    floor_peak_mps2: float
    passenger_peak_mps2: float
    level: ComfortLevel
    passenger_level: ComfortLevel


def seat_comfort(floor_mps2: ArrayLike, passenger_mps2: ArrayLike, /) -> SeatComfort:
    """Comfort levels from the floor (under-seat) and passenger accelerations of a pass.

    Parameters
    ----------
    floor_mps2, passenger_mps2
        Vertical accelerations, m/s², any shape (samples of one seat, or samples × seats); each needs at least
        one sample. Use the unfiltered channels: Table A2.9 gives no frequency band.

    Returns
    -------
    SeatComfort
        Peaks over every sample and seat, and their levels.

    Raises
    ------
    ValueError
        An empty or non-finite input (named).
    """
    peaks = []
    for name, a in (("floor_mps2", floor_mps2), ("passenger_mps2", passenger_mps2)):
        x = np.asarray(a, dtype=float)
        if x.size == 0:
            raise ValueError(f"{name} is empty: need at least one sample")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} has {int(x.size - np.count_nonzero(np.isfinite(x)))} non-finite sample(s)")
        peaks.append(float(np.max(np.abs(x))))
    floor, passenger = peaks
    return SeatComfort(floor_peak_mps2=floor, passenger_peak_mps2=passenger, level=comfort_level(floor),
                       passenger_level=comfort_level(passenger))
