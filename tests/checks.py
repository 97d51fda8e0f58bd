"""Checks of a general-model result recomputed from its public output alone, shared by the
tests of the static and the memory law."""

from __future__ import annotations

import math

import numpy as np


def length_gain_of_profile(track, res, points: int) -> float:
    """The lower run's growth between the end-wheel axes from a fine profile's arc length,
    less the chord correction of the pitch (docs/model.md §11.4): what ``res.length_gain``
    must be. The run is measured from each end wheel's lowest point; where the track meets
    an end wheel short of it (an end wheel lifted clear of its span: the junction angle
    negative, the junction outside the axes) the run from there counts, less the rim's arc
    back to the lowest point that the track does not follow."""
    prof = res.profile(points)
    big_l, r = track.road_wheel_span, track.road_wheel_radius
    first = math.radians(res.span_left_angle_deg[0])
    last = math.radians(res.span_right_angle_deg[-1])
    lo = min(0.0, r * math.sin(first))
    hi = max(big_l, big_l - r * math.sin(last))
    inside = (prof.x >= lo - 1e-12) & (prof.x <= hi + 1e-12)
    x, z = prof.x[inside], prof.z[inside]
    arc = np.sum(np.hypot(np.diff(x), np.diff(z))) - (x[-1] - x[0])
    # the rim's arc excess between such a junction and the lowest point, r (|φ| − sin |φ|)
    for phi in (first, last):
        if phi < 0:
            arc -= r * (-phi - math.sin(-phi))
    dz = res.wheel_sinkage[-1] - res.wheel_sinkage[0]
    dd = res.spring_compression[-1] - res.spring_compression[0]
    chord = (dz * dz - dd * dd) / (math.hypot(big_l, dz) + math.hypot(big_l, dd))
    return float(arc - chord)
