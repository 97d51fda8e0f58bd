"""Property tests over random valid track systems and terrains, and over invalid inputs."""

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import trackpressure as tp

SCALED = ("weight", "track_width", "road_wheel_radius", "idler_height", "sprocket_radius", "idler_radius",
          "suspension_stiffness", "initial_tension", "track_weight")  # fmt: skip


@st.composite
def track_and_terrain(draw):
    base = tp.paper_vehicle(draw(st.sampled_from(tp.PAPER_VEHICLES)))
    # designs around the paper's five: every continuous field within ±30 %, the counts,
    # angles and the tensioner varied, the wheel spacing kept like a real vehicle's
    changes = {f: getattr(base, f) * draw(st.floats(0.7, 1.3)) for f in SCALED}
    changes["road_wheels"] = draw(st.integers(max(2, base.road_wheels - 2), base.road_wheels + 2))
    changes["rollers"] = draw(st.integers(0, 5))
    spacing = base.road_wheel_span / (base.road_wheels - 1) / base.road_wheel_radius
    changes["road_wheel_span"] = (
        draw(st.floats(0.85, 1.15)) * spacing * changes["road_wheel_radius"] * (changes["road_wheels"] - 1)
    )
    changes["sprocket_angle_deg"] = base.sprocket_angle_deg + draw(st.floats(-10, 10))
    changes["idler_angle_deg"] = base.idler_angle_deg + draw(st.floats(-10, 10))
    changes["tensioner_stiffness"] = draw(st.sampled_from([math.inf, 500.0, 1000.0, 3000.0]))
    if draw(st.booleans()):
        changes["suspension_stiffness"] = math.inf
    try:
        track = base.replace(**changes)
    except ValueError:
        assume(False)
    n = draw(st.floats(0.2, 2.0))
    pbar = track.nominal_ground_pressure
    kmin = pbar / track.road_wheel_radius**n
    kmax = pbar / 0.001**n
    k = kmin * (kmax / kmin) ** draw(st.floats(0.0, 1.0))
    return track, tp.Terrain(k=k, n=n)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(track_and_terrain(), st.sampled_from(["exact", "linearized"]))
def test_random_valid_systems_converge_in_equilibrium(case, geometry):
    track, terrain = case
    try:
        r = tp.solve(track, terrain, geometry=geometry)
    except tp.ConvergenceError as e:
        # on the softest terrains drawn (uniform sinkage up to the wheel radius) soft springs
        # can compress the suspension until the track no longer reaches the sprocket or idler
        # on a tangent: the solver says so, and such a design is outside this property
        assume("leaves the model" not in str(e))
        raise
    assert r.converged and r.residual < 1e-10
    load = 4 * ((track.road_wheels - 1) * (r.R1 + r.R2) + r.R3)
    assert load == pytest.approx(track.weight, rel=1e-9)
    assert r.mmp >= r.mgp
    assert r.sinkage > r.junction_sinkage > r.min_sinkage >= 0
    assert r.track_tension > 0 and r.horizontal_tension > 0
    assert 0 < r.sprocket_angle_deg < 90 and 0 < r.idler_angle_deg < 90


FIELDS = ("weight", "track_width", "road_wheel_span", "road_wheel_radius", "sprocket_angle_deg",
          "idler_angle_deg", "idler_height", "sprocket_radius", "idler_radius", "suspension_stiffness",
          "tensioner_stiffness", "track_weight", "initial_tension", "road_wheels", "rollers")  # fmt: skip
BAD = st.one_of(
    st.just(0.0),
    st.just(math.nan),
    st.just(-math.inf),
    st.floats(max_value=-1e-9, allow_nan=False),
    st.just(-1),
    st.just("x"),
    st.none(),
)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(FIELDS), BAD)
def test_invalid_inputs_raise_value_error_naming_the_field(field, value):
    base = tp.paper_vehicle("III")
    if field in ("track_weight", "rollers") and value == 0 and not isinstance(value, bool):
        # zero is valid for these two: a straight upper run, no rollers
        assert getattr(base.replace(**{field: value}), field) == 0
        return
    with pytest.raises(ValueError) as exc:
        base.replace(**{field: value})
    assert field in str(exc.value)


@settings(max_examples=100, deadline=None)
@given(st.one_of(st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf)), st.floats(0.1, 3))
def test_invalid_k(k, n):
    with pytest.raises(ValueError, match="^k = "):
        tp.Terrain(k=k, n=n)
