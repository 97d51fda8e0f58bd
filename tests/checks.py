"""Checks of a general-model result recomputed from its public output alone, shared by the
tests of the static and the memory law."""

from __future__ import annotations

import math

import numpy as np


def length_gain_of_profile(track, res, points: int) -> float:
    """The lower run's growth between the end-wheel axes from a fine profile's arc length,
    less the chord correction of the pitch (docs/model.md §11.4): what ``res.length_gain``
    must be."""
    prof = res.profile(points)
    inside = (prof.x >= 0) & (prof.x <= track.road_wheel_span)
    x, z = prof.x[inside], prof.z[inside]
    arc = np.sum(np.hypot(np.diff(x), np.diff(z))) - (x[-1] - x[0])
    big_l = track.road_wheel_span
    dz = res.wheel_sinkage[-1] - res.wheel_sinkage[0]
    dd = res.spring_compression[-1] - res.spring_compression[0]
    chord = (dz * dz - dd * dd) / (math.hypot(big_l, dz) + math.hypot(big_l, dd))
    return float(arc - chord)
