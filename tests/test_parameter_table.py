"""The parameter table of the core is the one declaration of a track-system parameter:
the Python dataclass, the vehicle files, the sweeps and the validation follow from it."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import pytest

import trackpressure as tp
from trackpressure import _core, _tablegen
from trackpressure.batching import VARIABLE
from trackpressure.files import FIELD_DOCS, load_vehicle


def test_generated_module_is_up_to_date():
    """python/trackpressure/_params.py is what the generator renders from the table of the
    built core: a row added to the table without regenerating fails here."""
    text = pathlib.Path(_tablegen.TARGET).read_text()
    assert text == _tablegen.render(_core.parameters())


def test_dataclass_fields_are_the_table():
    table = _core.parameters()
    fields = dataclasses.fields(tp.TrackSystem)
    assert [f.name for f in fields] == [p["name"] for p in table]
    for f, p in zip(fields, table):
        assert (f.default is dataclasses.MISSING) == p["required"], f.name
        if p["default"] is not None:
            assert f.default == p["default"]
        assert p["unit"] and p["meaning"] and p["valid"] and p["symbol"], p
        assert f.name in (tp.TrackSystem.__doc__ or "")
    assert list(tp.PARAMETERS) == [p["name"] for p in table]
    assert set(FIELD_DOCS) == set(tp.PARAMETERS)
    assert set(VARIABLE) == {p["name"] for p in table if p["sweep"] != "no"}


def _outside(p: dict) -> list:
    """Values outside a parameter's range, as its table row states it."""
    valid = p["valid"]
    if "strictly between 0 and 90" in valid:
        out = [0.0, 90.0, math.nan]
    elif "integer in [" in valid:
        low, high = (int(v) for v in valid.split("[")[1].rstrip("]").split(","))
        out = [low - 1, high + 1]
    elif "> 0" in valid and "inf" in valid:
        out = [0.0, -1.0, math.nan]
    elif ">= 0" in valid:
        out = [-1e-9, math.inf, math.nan]
    elif "> 0" in valid:
        out = [0.0, -1.0, math.inf, math.nan]
    else:  # a finite number
        out = [math.inf, math.nan]
    if p["kind"] == "list":
        return [(1.0, x) for x in out]
    return out


@pytest.mark.parametrize("name", list(tp.PARAMETERS))
def test_every_parameter_is_validated_by_its_row(name):
    """Each parameter's out-of-range values raise an InvalidParameterError that names it
    and quotes the valid range of its row."""
    p = next(q for q in _core.parameters() if q["name"] == name)
    base = tp.paper_vehicle("I")
    for value in _outside(p):
        with pytest.raises(tp.InvalidParameterError) as e:
            base.replace(**{name: value})
        assert e.value.name == name, (name, value, str(e.value))
        assert p["valid"] in str(e.value), (name, value, str(e.value))


def test_a_vehicle_file_carries_every_parameter(tmp_path):
    t = tp.paper_vehicle("I").replace(
        upper_spans=(0.7,) * 5,
        cg_offset=0.2,
        wheel_positions=(0, 0.75, 1.5, 2.25, 3.0, 3.75, 4.5),
        wheel_stiffness=(200.0,) * 6 + (math.inf,),
        track_gauge=2.6,
        ground_clearance=0.45,
        belly_width=2.0,
    )
    path = tmp_path / "v.toml"
    path.write_text(t.to_toml())
    for name in tp.PARAMETERS:
        assert f"{name} = " in path.read_text()
    assert load_vehicle(path) == t


def test_parameter_docs_are_up_to_date():
    """docs/parameters.md is what the generator renders from the table (in a source tree)."""
    docs = pathlib.Path(__file__).parents[1] / "docs" / "parameters.md"
    if not docs.parent.is_dir():  # the tests run outside the source tree: nothing to compare
        return
    assert docs.read_text() == _tablegen.render_docs(_core.parameters())
