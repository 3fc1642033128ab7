"""Configuration of one XELA uSkin module read through a running xela_server."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from handsdk.config import DeviceConfig


class XelaWsConfig(DeviceConfig):
    """Which server, which module.

    >>> XelaWsConfig(sensor=1, model="uSPa44").layout_name
    'xela_uspa44_16'
    """

    backend: Literal["xela_ws"] = "xela_ws"
    url: str = Field("ws://127.0.0.1:5000", description="xela_server websocket (default port 5000)")
    sensor: int = Field(1, ge=1, description="module position number, the JSON key (\"1\", \"2\"...)")
    model: str = Field("uSCuAH", description="XELA model string the module must report; picks the layout")
    layout: str | None = Field(None, description="layout name or JSON path; None: the model's layout")
    use_server_forces: bool = Field(True, description="use the server's 'calibrated' forces when it "
                                    "sends them (calibration = on in xServ.ini)")
    connect_timeout: float = Field(2.0, gt=0, description="s to wait for this module's first reading")
    frame_timeout: float = Field(1.0, gt=0, description="s to wait for each new reading (tare() waits "
                                 "for fresh readings) before giving up with DeviceTimeoutError")
    backoff_initial: float = Field(0.1, gt=0, description="s before the first reconnect try")
    backoff_max: float = Field(5.0, gt=0, description="s, longest wait between reconnect tries")

    @model_validator(mode="after")
    def _model_has_a_layout(self) -> XelaWsConfig:
        from handsdk.drivers.xela_ws.protocol import MODEL_LAYOUTS

        if self.layout is None and self.model not in MODEL_LAYOUTS:
            raise ValueError(f"no layout for XELA model {self.model!r} (known: "
                             f"{', '.join(sorted(MODEL_LAYOUTS))}); give 'layout' explicitly")
        return self

    @property
    def layout_name(self) -> str:
        from handsdk.drivers.xela_ws.protocol import layout_for_model

        return self.layout if self.layout is not None else layout_for_model(self.model)
