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


# -- hostile values (issue 38 item 6): any message parses or raises ProtocolError, nothing else ----
def _digits(min_size: int, max_size: int) -> st.SearchStrategy[str]:
    return st.text("0123456789", min_size=min_size, max_size=max_size).map(lambda s: "1" + s)


hostile_tokens = st.one_of(
    _digits(0, 20), _digits(300, 400), _digits(4300, 4400),  # fine, OverflowError in float(), ValueError in int()
    st.sampled_from(["NaN", "Infinity", "-Infinity", "-1", "0", "1.5e308", "1e999", "true", "null", "[]", "{}"]),
    st.text(max_size=6).map(json.dumps),  # any string, Unicode digits included
)
hostile_keys = st.sampled_from(["1", "2", "01", "\u00b2", "\u0663", "\uff11", "type", "message"]) | st.text(max_size=3)


@settings(max_examples=400, deadline=None)
@given(hostile_tokens, hostile_tokens, hostile_tokens, hostile_tokens, hostile_keys,
       st.sampled_from(["7FFF,8000,7530", "\u0661,2,3", "0x1,2,3", "1_0,2,3", "FFFFF,1,2", ""]))
def test_hostile_values_parse_or_raise_protocol_error(number, taxels, stamp, force, key, data):
    text = (f'{{"message": {number}, {json.dumps(key)}: {{"time": {stamp}, "model": "uSPa44", '
            f'"taxels": {taxels}, "data": {json.dumps(data)}, "calibrated": [{force}, 0, 0]}}}}')
    try:
        broadcast = parse_message(text)
    except ProtocolError:
        return
    for reading in (broadcast.sensors.values() if broadcast else []):
        assert reading.counts.shape == (1, 3) and reading.time is not None and np.isfinite(reading.time)


@pytest.mark.parametrize("name", sorted(__import__("handsdk.sim.emulators.xela_server",
                                                   fromlist=["HOSTILE_MESSAGES"]).HOSTILE_MESSAGES))
def test_every_hostile_message_of_the_emulator_parses_or_raises_protocol_error(name):
    from handsdk.sim.emulators.xela_server import HOSTILE_MESSAGES

    try:
        broadcast = parse_message(HOSTILE_MESSAGES[name])
    except ProtocolError:
        return
    assert broadcast is None or broadcast.sensors == {}  # nothing of them is a reading


def test_only_ascii_digit_keys_are_sensors():
    text = json.dumps({"message": 2, "\u00b2": {"model": "uSPa44", "taxels": 1, "data": "1,2,3"},
                       "3": {"model": "uSPa44", "taxels": 1, "data": "1,2,3"}})
    assert sorted(parse_message(text).sensors) == [3]


def test_the_server_time_is_kept_and_optional():
    text = '{"message": 2, "1": {"time": 1700000000.25, "model": "uSPa44", "taxels": 1, "data": "1,2,3"}}'
    assert parse_message(text).sensors[1].time == 1700000000.25
    assert parse_message(text.replace('"time": 1700000000.25, ', "")).sensors[1].time is None


# -- one connection's ordering: duplicates and late broadcasts are dropped and counted ------------
@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 3000), min_size=1, max_size=40))
def test_a_connection_keeps_the_newest_broadcast_and_counts_the_rest(numbers):
    from handsdk.drivers.xela_ws.connection import REORDER_WINDOW, XelaConnection

    connection = XelaConnection("ws://unused")
    newest = None
    for step, number in enumerate(numbers):
        reading = XelaSensorReading(1, "uSPa44", float(number), np.full((16, 3), float(number)), None)
        connection.on_message(format_message(number, [reading]), received=float(step))
        if newest is None or not newest - REORDER_WINDOW <= number <= newest:
            newest = number
        assert connection.latest(1).reading.time == newest
    stats = connection.stats
    assert stats.messages + stats.duplicates + stats.late == len(numbers) and stats.bad == 0
