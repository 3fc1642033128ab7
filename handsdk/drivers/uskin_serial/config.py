"""Configuration of a uSkin module on the lab's serial board (pydantic, imports no pyserial)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from handsdk.config import DeviceConfig


class UskinSerialConfig(DeviceConfig):
    """One tactile module: which port, which (board, sensor) in the stream, which layout.

    >>> UskinSerialConfig(port="/dev/ttyUSB0").sensor_id
    0
    """

    backend: Literal["uskin_serial"] = "uskin_serial"
    port: str = Field(description="device path or pyserial URL: /dev/serial/by-id/..., "
                      "socket://127.0.0.1:PORT, loop://; prefer by-id names, they survive a replug")
    baudrate: int = Field(3_000_000, gt=0, description="bit/s; one 24-taxel sensor at 1 kHz sends "
                          "153-byte frames, 1.53 Mbit/s on the wire with start and stop bits, so 3 Mbit/s "
                          "carries one with margin; two on one port at 1 kHz need 3.06 Mbit/s, more than that")
    board_id: int | None = Field(None, ge=0, le=255, description="board id to accept; None: any "
                                 "(one board per port)")
    sensor_id: int = Field(0, ge=0, le=255, description="sensor id of this module on its board")
    layout: str = Field("seed_fingertip_24", description="tactile layout name or JSON path; its "
                        "taxel count must match the frames' N (connect() refuses a mismatch)")
    connect_timeout: float = Field(1.0, gt=0, description="s to wait for the first frame at "
                                   "connect(); nothing by then means wrong port or sensor id")
    frame_timeout: float = Field(0.5, gt=0, description="s to wait for each new frame (tare() waits "
                                 "for fresh frames) before giving up with DeviceTimeoutError")
    backoff_initial: float = Field(0.05, gt=0, description="s before the first reopen after an unplug")
    backoff_max: float = Field(2.0, gt=0, description="s, longest wait between reopen tries")
