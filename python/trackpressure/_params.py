"""The track-system parameters, generated from the core's parameter table
(rust/src/params.rs) by ``python python/trackpressure/_tablegen.py``: do not edit."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, NamedTuple

#: the fields' documentation (a docstring's Attributes section)
FIELDS_DOC: Final[str] = """\
    Attributes:
        weight: W, vehicle weight, kN; valid: a finite number > 0 kN.
        track_width: b, track width, m; valid: a finite number > 0 m.
        road_wheel_span: L, distance between the centres of the end road wheels, m; valid: a
            finite number > 0 m.
        road_wheel_radius: r, road-wheel radius, m; valid: a finite number > 0 m.
        road_wheels: N, road wheels per track; valid: an integer in [2, 10000].
        sprocket_angle_deg: α0, angle of the track to the horizontal on the sprocket side,
            vehicle on hard ground, deg; valid: an angle strictly between 0 and 90 degrees.
        idler_angle_deg: β0, the same on the tensioning-wheel (idler) side, deg; valid: an angle
            strictly between 0 and 90 degrees.
        idler_height: a0, vertical distance from the road-wheel centre up to the tensioning-
            wheel centre, hard ground, m; valid: a finite number > 0 m.
        sprocket_radius: r_s, sprocket radius, m; valid: a finite number > 0 m.
        idler_radius: r_t, tensioning-wheel radius, m; valid: a finite number > 0 m.
        suspension_stiffness: k_s, combined suspension stiffness of one track (inf: rigid),
            kN/m; valid: > 0 kN/m (inf for an infinitely stiff element).
        tensioner_stiffness: k_t, track-tensioner spring stiffness (inf: fixed tensioning
            wheel), kN/m; valid: > 0 kN/m (inf for an infinitely stiff element).
        track_weight: ρ, track weight per unit track length (0: straight upper run), kN/m;
            valid: a finite number >= 0 kN/m.
        rollers: m, supporting rollers; valid: an integer in [0, 10000].
        initial_tension: T0, initial track tension per unit track width, hard ground, kN/m;
            valid: a finite number > 0 kN/m.
        upper_spans: λ_1..λ_{m+1}, horizontal spacings of the upper-run supports from the
            sprocket to the tensioning wheel, m; valid: None or a list, each element a finite
            number > 0 m; default: m + 1 equal spans over the hard-ground sprocket-idler
            distance.
        track_pitch: t_p, track pitch, for Rowland's formula and the drawn links only, m; valid:
            None or a finite number > 0 m; default: None (Rowland's formula then asks for it).
        cg_offset: L/2 − x_G, horizontal distance of the centre of gravity from the middle of L,
            positive toward the sprocket-end road wheel (general model), m; valid: a finite
            number (m); default: 0.
        wheel_positions: x_i, the N road-wheel stations from the sprocket-end road-wheel axis,
            first 0 and last L (general model), m; valid: None or a list, each element a finite
            number (m); default: equal spacing.
        wheel_stiffness: k_i, the N road-wheel spring stiffnesses (inf: rigid; general model),
            kN/m; valid: None or a list, each element > 0 kN/m (inf for an infinitely stiff
            element); default: suspension_stiffness / N each.
        track_gauge: g, centre distance of the two tracks, for the stress in the soil below the
            vehicle, m; valid: None or a finite number > 0 m; default: None (needed only for the
            soil stress).
        ground_clearance: h_b, height of the hull's flat belly above the road wheels' lowest
            points, vehicle on hard ground (general model), m; valid: None or a finite number >
            0 m; default: None (no belly: the hull never meets the terrain).
        belly_width: B_b, width of the hull's belly, the whole vehicle (general model), m;
            valid: None or a finite number > 0 m; default: None (needed with ground_clearance).
"""


@dataclass(frozen=True)
class TrackFields:
    """The fields of a track system (units: m, kN, kN/m; angles in degrees); see
    :class:`trackpressure.TrackSystem`."""

    weight: float
    track_width: float
    road_wheel_span: float
    road_wheel_radius: float
    road_wheels: int
    sprocket_angle_deg: float
    idler_angle_deg: float
    idler_height: float
    sprocket_radius: float
    idler_radius: float
    suspension_stiffness: float
    tensioner_stiffness: float
    track_weight: float
    rollers: int
    initial_tension: float
    upper_spans: tuple[float, ...] | None = None
    track_pitch: float | None = None
    cg_offset: float = 0.0
    wheel_positions: tuple[float, ...] | None = None
    wheel_stiffness: tuple[float, ...] | None = None
    track_gauge: float | None = None
    ground_clearance: float | None = None
    belly_width: float | None = None


class Parameter(NamedTuple):
    """One row of the parameter table."""

    symbol: str
    unit: str
    kind: str
    valid: str
    required: bool
    default_text: str
    sweep: str
    meaning: str


#: the parameter table, in the core's order
PARAMETERS: Final[dict[str, Parameter]] = {
    "weight": Parameter(
        symbol="W",
        unit="kN",
        kind="real",
        valid="a finite number > 0 kN",
        required=True,
        default_text="",
        sweep="yes",
        meaning="vehicle weight",
    ),
    "track_width": Parameter(
        symbol="b",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="track width",
    ),
    "road_wheel_span": Parameter(
        symbol="L",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="distance between the centres of the end road wheels",
    ),
    "road_wheel_radius": Parameter(
        symbol="r",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="road-wheel radius",
    ),
    "road_wheels": Parameter(
        symbol="N",
        unit="-",
        kind="count",
        valid="an integer in [2, 10000]",
        required=True,
        default_text="",
        sweep="yes",
        meaning="road wheels per track",
    ),
    "sprocket_angle_deg": Parameter(
        symbol="α0",
        unit="deg",
        kind="angle",
        valid="an angle strictly between 0 and 90 degrees",
        required=True,
        default_text="",
        sweep="yes",
        meaning="angle of the track to the horizontal on the sprocket side, vehicle on hard ground",
    ),
    "idler_angle_deg": Parameter(
        symbol="β0",
        unit="deg",
        kind="angle",
        valid="an angle strictly between 0 and 90 degrees",
        required=True,
        default_text="",
        sweep="yes",
        meaning="the same on the tensioning-wheel (idler) side",
    ),
    "idler_height": Parameter(
        symbol="a0",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="vertical distance from the road-wheel centre up to the tensioning-wheel centre, hard ground",
    ),
    "sprocket_radius": Parameter(
        symbol="r_s",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="sprocket radius",
    ),
    "idler_radius": Parameter(
        symbol="r_t",
        unit="m",
        kind="real",
        valid="a finite number > 0 m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="tensioning-wheel radius",
    ),
    "suspension_stiffness": Parameter(
        symbol="k_s",
        unit="kN/m",
        kind="real",
        valid="> 0 kN/m (inf for an infinitely stiff element)",
        required=True,
        default_text="",
        sweep="yes",
        meaning="combined suspension stiffness of one track (inf: rigid)",
    ),
    "tensioner_stiffness": Parameter(
        symbol="k_t",
        unit="kN/m",
        kind="real",
        valid="> 0 kN/m (inf for an infinitely stiff element)",
        required=True,
        default_text="",
        sweep="yes",
        meaning="track-tensioner spring stiffness (inf: fixed tensioning wheel)",
    ),
    "track_weight": Parameter(
        symbol="ρ",
        unit="kN/m",
        kind="real",
        valid="a finite number >= 0 kN/m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="track weight per unit track length (0: straight upper run)",
    ),
    "rollers": Parameter(
        symbol="m",
        unit="-",
        kind="count",
        valid="an integer in [0, 10000]",
        required=True,
        default_text="",
        sweep="yes",
        meaning="supporting rollers",
    ),
    "initial_tension": Parameter(
        symbol="T0",
        unit="kN/m",
        kind="real",
        valid="a finite number > 0 kN/m",
        required=True,
        default_text="",
        sweep="yes",
        meaning="initial track tension per unit track width, hard ground",
    ),
    "upper_spans": Parameter(
        symbol="λ_1..λ_{m+1}",
        unit="m",
        kind="list",
        valid="None or a list, each element a finite number > 0 m",
        required=False,
        default_text="m + 1 equal spans over the hard-ground sprocket-idler distance",
        sweep="no",
        meaning="horizontal spacings of the upper-run supports from the sprocket to the tensioning wheel",
    ),
    "track_pitch": Parameter(
        symbol="t_p",
        unit="m",
        kind="optional real",
        valid="None or a finite number > 0 m",
        required=False,
        default_text="None (Rowland's formula then asks for it)",
        sweep="no",
        meaning="track pitch, for Rowland's formula and the drawn links only",
    ),
    "cg_offset": Parameter(
        symbol="L/2 − x_G",
        unit="m",
        kind="real",
        valid="a finite number (m)",
        required=False,
        default_text="0",
        sweep="general",
        meaning="horizontal distance of the centre of gravity from the middle of L, positive toward the sprocket-end road wheel (general model)",
    ),
    "wheel_positions": Parameter(
        symbol="x_i",
        unit="m",
        kind="list",
        valid="None or a list, each element a finite number (m)",
        required=False,
        default_text="equal spacing",
        sweep="no",
        meaning="the N road-wheel stations from the sprocket-end road-wheel axis, first 0 and last L (general model)",
    ),
    "wheel_stiffness": Parameter(
        symbol="k_i",
        unit="kN/m",
        kind="list",
        valid="None or a list, each element > 0 kN/m (inf for an infinitely stiff element)",
        required=False,
        default_text="suspension_stiffness / N each",
        sweep="no",
        meaning="the N road-wheel spring stiffnesses (inf: rigid; general model)",
    ),
    "track_gauge": Parameter(
        symbol="g",
        unit="m",
        kind="optional real",
        valid="None or a finite number > 0 m",
        required=False,
        default_text="None (needed only for the soil stress)",
        sweep="no",
        meaning="centre distance of the two tracks, for the stress in the soil below the vehicle",
    ),
    "ground_clearance": Parameter(
        symbol="h_b",
        unit="m",
        kind="optional real",
        valid="None or a finite number > 0 m",
        required=False,
        default_text="None (no belly: the hull never meets the terrain)",
        sweep="general",
        meaning="height of the hull's flat belly above the road wheels' lowest points, vehicle on hard ground (general model)",
    ),
    "belly_width": Parameter(
        symbol="B_b",
        unit="m",
        kind="optional real",
        valid="None or a finite number > 0 m",
        required=False,
        default_text="None (needed with ground_clearance)",
        sweep="general",
        meaning="width of the hull's belly, the whole vehicle (general model)",
    ),
}
