"""The xela_server websocket JSON: parsing, and the model string -> layout map.

Facts (reference/tactile.md 4.1 and 4.3; mcsix/xela_server_ros ``scripts/xela_service`` and README,
mcsix/xela_server_ros2, penn-figueroa-lab/xela_setup ``example.py``):

* ``xela_server`` listens on ``ws://<ip>:5000`` (default port 5000, ``launch/service.launch``);
* one JSON object per broadcast; ``"message"`` is a running number, and the first message after
  connecting is ``"Welcome"``; PENN also checks ``"type": "routine"``;
* every numeric string key (``"1"``, ``"2"``...) is one sensor module with ``"time"`` (epoch s),
  ``"sensor"`` (position), ``"model"`` (``uSPa44``, ``uSPa46``, ``uSCuAH``...), ``"taxels"`` (N),
  ``"data"``: 3N comma-separated hex strings, x y z per taxel, "from top left, line by line";
  optional ``"calibrated"``: 3N forces in N (v1.8.0 may send integer 0s there);
* raw values are unsigned 16-bit (``msg/Taxel.msg``: uint16 x, y, z).

This module imports nothing from handsdk but the errors.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ProtocolError
from handsdk.interfaces.samples import FloatArray

DEFAULT_PORT = 5000

# XELA model string -> layout name in handsdk/layouts (reference/tactile.md 4.5)
MODEL_LAYOUTS: dict[str, str] = {
    "uSCuAH": "xela_uscuah_30",
    "uSPa44": "xela_uspa44_16",
    "uSPa46": "xela_uspa46_24",
}


def layout_for_model(model: str) -> str:
    """Layout name for a XELA model string.

    >>> layout_for_model("uSPa44")
    'xela_uspa44_16'

    Raises:
        ProtocolError: a model this SDK has no layout for.
    """
    try:
        return MODEL_LAYOUTS[model]
    except KeyError as err:
        raise ProtocolError(f"no tactile layout for XELA model {model!r}; known: "
                            f"{', '.join(sorted(MODEL_LAYOUTS))}. Add a layout JSON and map it") from err


@dataclass(frozen=True)
class XelaSensorReading:
    """One module in one broadcast.

    Attributes:
        sensor: position number (the JSON key).
        model: XELA model string.
        time: s, the server's epoch timestamp of the reading, or None when it sends none.
        counts: (n_taxels, 3) raw counts, x y z.
        forces: (n_taxels, 3) N, or None when the server sends no calibrated forces.
    """

    sensor: int
    model: str
    time: float | None
    counts: FloatArray
    forces: FloatArray | None


@dataclass(frozen=True)
class XelaBroadcast:
    """One broadcast: its message number and the modules in it, by position number."""

    message: int
    sensors: dict[int, XelaSensorReading]


# A sensor key is ASCII digits only: str.isdigit() also accepts '²' or '٣', which int() refuses.
_SENSOR_KEY = re.compile(r"[0-9]{1,6}")
MAX_TAXELS = 4096  # far above any XELA module (the largest have a few hundred taxels)


def _brief(value: object) -> str:
    """``value`` for an error message: short, and safe for integers of any size."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"<an integer of {value.bit_length()} bits>"
    text = repr(value)
    return text if len(text) <= 30 else text[:27] + "..."


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(value: object) -> bool:
    """A finite JSON number; an integer too large for a float (``OverflowError``) is not."""
    if not _is_number(value):
        return False
    try:
        return math.isfinite(value)  # type: ignore[arg-type]
    except OverflowError:
        return False


_HEX_DIGITS = frozenset("0123456789abcdefABCDEF")


def _hex_values(data: object, where: str) -> list[int]:
    items = data.split(",") if isinstance(data, str) else data
    if not isinstance(items, list):
        raise ProtocolError(f"{where}: 'data' is neither a string nor a list")
    values = []
    for item in items:
        if not isinstance(item, str):
            raise ProtocolError(f"{where}: 'data' item {_brief(item)} is not a hex string")
        text = item.strip()
        # int(x, 16) also takes '0x', '_' separators and Unicode digits; the server writes plain hex
        if not text or not all(c in _HEX_DIGITS for c in text):
            raise ProtocolError(f"{where}: 'data' item {_brief(item)} is not hex")
        value = int(text, 16) if len(text) <= 8 else 1 << 32
        if value > 0xFFFF:
            raise ProtocolError(f"{where}: 'data' value {_brief(item)} is outside 16 bits")
        values.append(value)
    return values


def _sensor(key: str, entry: object) -> XelaSensorReading:
    where = f"XELA sensor {key}"
    if not isinstance(entry, dict):
        raise ProtocolError(f"{where}: entry is not an object")
    model, n_taxels, stamp = entry.get("model"), entry.get("taxels"), entry.get("time")
    if not isinstance(model, str) or not isinstance(n_taxels, int) or isinstance(n_taxels, bool):
        raise ProtocolError(f"{where}: missing or bad 'model' ({_brief(model)}) or 'taxels' ({_brief(n_taxels)})")
    if not 1 <= n_taxels <= MAX_TAXELS:
        raise ProtocolError(f"{where}: 'taxels' {_brief(n_taxels)} is outside 1..{MAX_TAXELS}")
    if stamp is not None and not _finite(stamp):
        raise ProtocolError(f"{where}: 'time' {_brief(stamp)} is not a finite number")
    values = _hex_values(entry.get("data"), where)
    if len(values) != 3 * n_taxels:
        raise ProtocolError(f"{where}: {len(values)} data values for {n_taxels} taxels (want {3 * n_taxels})")
    forces = None
    calibrated = entry.get("calibrated")
    if calibrated is not None:
        if not isinstance(calibrated, list) or len(calibrated) != 3 * n_taxels \
                or not all(_finite(v) for v in calibrated):
            raise ProtocolError(f"{where}: 'calibrated' must be {3 * n_taxels} finite numbers")
        forces = np.asarray(calibrated, dtype=np.float64).reshape(n_taxels, 3)
    counts = np.asarray(values, dtype=np.float64).reshape(n_taxels, 3)
    return XelaSensorReading(int(key), model, None if stamp is None else float(stamp), counts, forces)


def parse_message(text: str | bytes) -> XelaBroadcast | None:
    """Parse one websocket message; None for the ``"Welcome"`` message.

    Any input either parses or raises :class:`ProtocolError`, never another exception: the reader
    thread counts a bad message and goes on.

    >>> msg = '{"message": 3, "1": {"model": "uSPa44", "taxels": 1, "data": "7FFF,8000,7530"}}'
    >>> parse_message(msg).sensors[1].counts.tolist()
    [[32767.0, 32768.0, 30000.0]]

    Raises:
        ProtocolError: not JSON, or a sensor entry breaks the format.
    """
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as err:  # JSONDecodeError, bad UTF-8, integers over 4300 digits
        raise ProtocolError(f"XELA message is not JSON: {err!s:.200}") from err
    if not isinstance(obj, dict):
        raise ProtocolError("XELA message is not a JSON object")
    number = obj.get("message")
    if number == "Welcome":
        return None
    if isinstance(number, bool) or not isinstance(number, int):
        raise ProtocolError(f"XELA message number {_brief(number)} is not an integer")
    sensors = {}
    for key, entry in obj.items():
        if _SENSOR_KEY.fullmatch(key):
            reading = _sensor(key, entry)
            if reading.sensor in sensors:
                raise ProtocolError(f"XELA message {_brief(number)}: sensor {reading.sensor} appears twice")
            sensors[reading.sensor] = reading
    return XelaBroadcast(number, sensors)


def format_message(number: int | str, readings: list[XelaSensorReading]) -> str:
    """A broadcast as xela_server writes it (the emulated server's side)."""
    obj: dict[str, object] = {"message": number, "type": "routine"}
    for reading in readings:
        flat = np.clip(np.rint(reading.counts), 0, 0xFFFF).astype(int).ravel()
        entry: dict[str, object] = {} if reading.time is None else {"time": reading.time}
        entry.update({"sensor": str(reading.sensor), "model": reading.model,
                      "taxels": int(reading.counts.shape[0]), "data": ",".join(f"{v:04X}" for v in flat)})
        if reading.forces is not None:
            entry["calibrated"] = [float(v) for v in reading.forces.ravel()]
        obj[str(reading.sensor)] = entry
    return json.dumps(obj)
