"""The xela_server JSON parser: documented shapes, malformed input, random input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.drivers.xela_ws.protocol import (
    MODEL_LAYOUTS,
    XelaSensorReading,
    format_message,
    layout_for_model,
    parse_message,
)
from handsdk.interfaces import ProtocolError
from handsdk.layouts import load_layout


def test_welcome_is_not_a_reading():
    assert parse_message('{"message": "Welcome"}') is None


def test_message_written_by_hand():
    # as XR1's README describes it: hex strings x, y, z per taxel, optional calibrated forces
    text = json.dumps({"message": 17, "type": "routine",
                       "1": {"time": 1700000000.5, "sensor": "1", "model": "uSPa44", "taxels": 2,
                             "data": "81F6,79D0,753C,7FFF,8000,FFFF",
                             "calibrated": [0.1, -0.2, 1.5, 0, 0, 0]}})
    broadcast = parse_message(text)
    assert broadcast.message == 17
    reading = broadcast.sensors[1]
    assert reading.model == "uSPa44" and reading.time == 1700000000.5
    assert reading.counts.tolist() == [[33270, 31184, 30012], [32767, 32768, 65535]]
    assert reading.forces.tolist() == [[0.1, -0.2, 1.5], [0.0, 0.0, 0.0]]  # 1.8.0's integer zeros


def test_data_as_a_list_of_strings():
    text = '{"message": 1, "2": {"model": "uSPa44", "taxels": 1, "data": ["1", "2", "3"]}}'
    assert parse_message(text).sensors[2].counts.tolist() == [[1, 2, 3]]


@pytest.mark.parametrize("entry, match", [
    ({"model": "uSPa44", "taxels": 2, "data": "1,2,3"}, "3 data values for 2 taxels"),
    ({"model": "uSPa44", "taxels": 1, "data": "1,2,zz"}, "not hex"),
    ({"model": "uSPa44", "taxels": 1, "data": "1,2,10000"}, "outside 16 bits"),
    ({"taxels": 1, "data": "1,2,3"}, "missing"),
    ({"model": "uSPa44", "taxels": 1, "data": "1,2,3", "calibrated": [1, 2]}, "calibrated"),
    ({"model": "uSPa44", "taxels": 1, "data": "1,2,3", "calibrated": [1, 2, float("nan")]}, "calibrated"),
])
def test_malformed_entries_raise_protocol_error(entry, match):
    with pytest.raises(ProtocolError, match=match):
        parse_message(json.dumps({"message": 1, "1": entry}))


def test_not_json_raises_protocol_error():
    with pytest.raises(ProtocolError, match="not JSON"):
        parse_message("{oops")


def test_every_mapped_model_has_a_layout_of_its_size():
    sizes = {"uSCuAH": 30, "uSPa44": 16, "uSPa46": 24}  # reference/tactile.md 4.5
    for model, layout in MODEL_LAYOUTS.items():
        assert load_layout(layout).n_taxels == sizes[model] and load_layout(layout).model == model
    with pytest.raises(ProtocolError, match="no tactile layout"):
        layout_for_model("uSPrDS")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200) | st.binary(max_size=200))
def test_any_input_parses_or_raises_protocol_error(text):
    try:
        parse_message(text)
    except ProtocolError:
        pass


json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                           lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=3), c, max_size=4),
                           max_leaves=12)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(["message", "1", "2", "type"]), json_values, max_size=4))
def test_any_json_object_parses_or_raises_protocol_error(obj):
    try:
        broadcast = parse_message(json.dumps(obj))
    except ProtocolError:
        return
    for reading in (broadcast.sensors.values() if broadcast else []):
        assert reading.counts.shape[1] == 3 and np.all((reading.counts >= 0) & (reading.counts <= 65535))


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(sorted(MODEL_LAYOUTS)), st.integers(1, 99), st.integers(0, 10**6), st.booleans(), st.data())
def test_round_trip(model, sensor, number, with_forces, data):
    n = load_layout(layout_for_model(model)).n_taxels
    counts = np.array(data.draw(st.lists(st.integers(0, 65535), min_size=3 * n, max_size=3 * n)), float).reshape(n, 3)
    forces = np.linspace(-1, 1, 3 * n).reshape(n, 3) if with_forces else None
    text = format_message(number, [XelaSensorReading(sensor, model, 12.5, counts, forces)])
    reading = parse_message(text).sensors[sensor]
    assert reading.model == model and np.array_equal(reading.counts, counts)
    assert (reading.forces is None) == (forces is None)
