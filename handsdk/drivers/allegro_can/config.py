"""Configuration of the Allegro V4 CAN hand (pydantic; imports no python-can).

Every field says its unit and why it exists; unknown keys are refused (``DeviceConfig``).

>>> cfg = AllegroCanConfig(interface="virtual", channel="test", side="left")
>>> cfg.position_period_ms, cfg.bitrate
(3, 1000000)
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from handsdk.config import DeviceConfig
from handsdk.hands import allegro

Vector16 = tuple[float, float, float, float, float, float, float, float,
                 float, float, float, float, float, float, float, float]


class AllegroCanConfig(DeviceConfig):
    """How to reach one Allegro V4 hand and how to control it."""

    backend: Literal["allegro_can"] = "allegro_can"
    interface: str = Field("socketcan", description="python-can interface: socketcan, pcan, "
                           "kvaser, slcan, virtual, ... (reference/allegro.md §1.1 adapters)")
    channel: str = Field("can0", description="bus channel: can0 (SocketCAN), PCAN_USBBUS1 (PCAN), "
                         "any name on virtual. ROS2 puts the right hand on can0, left on can1")
    bitrate: int = Field(1_000_000, description="bit/s; the hand talks at 1 Mbit/s (§1.1)")
    side: Literal["right", "left"] = Field("right", description="checked against HAND_INFO "
                                           "byte 4 at connect (§1.4); gravity model side")
    hand_id: int = Field(0, ge=0, le=3, description="2-bit id in the low bits of every CAN id "
                         "(§1.2); 0 unless changed with CONFIG")
    position_period_ms: int = Field(3, ge=2, le=1000, description="ms between position streams "
                                    "(SET_PERIOD); 3 ms = 333 Hz in every public driver (§1.6); "
                                    "1 ms overloads the bus (§5.2)")
    temperature_period_ms: int = Field(500, ge=0, le=65535, description="ms between temperature "
                                       "streams; ROS2 uses 500 (§1.6); 0 = off")
    temperature_layout: Literal["int32", "per_joint"] = Field(
        "per_joint", description="TEMPERATURE payload: int32 per sensor (LNX4/ROS4) or 4 x uint8 "
        "per joint (ROS2); the public drivers disagree (§1.3). per_joint is the default because it "
        "also reads an int32 sender right (below 256 C its upper bytes are 0 and we use the max), "
        "while int32 misreads a per_joint sender")
    max_temperature_c: float = Field(70.0, gt=0, description="deg C; a reported temperature above "
                                     "this faults the hand (our margin; the firmware's own "
                                     "high-temperature bit faults it too)")
    kp_pwm: Vector16 = Field(tuple(allegro.KP_PWM), description="PWM counts per rad, CAN joint "
                             "order; ROS4 gains_pd.yaml (§2.2)")
    kd_pwm: Vector16 = Field(tuple(allegro.KD_PWM), description="PWM counts * s per rad; ROS4 "
                             "gains_pd.yaml (§2.2)")
    torque_scale: float = Field(1.0, gt=0, le=1.0, description="fraction of the published "
                                "per-joint PWM limits (§1.5) to allow; `handsdk check` uses less")
    gravity_compensation: bool = Field(False, description="add the link weights' joint torques "
                                       "from the MuJoCo model, as BHand GRAVITY_COMP does (§2.4)")
    palm_quat: tuple[float, float, float, float] = Field(
        (0.7071067811865476, 0.0, 0.7071067811865475, 0.0),
        description="palm orientation in the world (w, x, y, z), gravity along world -z; the "
        "default is the model's mounting (§3 palm quat 0 1 0 1)")
    velocity_cutoff_hz: float = Field(30.0, gt=0, description="Hz, low-pass on the velocity "
                                      "estimate; ROS2 LOWPASS_FILTER_CUTOFF_FREQ (§2.1)")
    max_step: float = Field(0.05, gt=0, description="rad, largest target change in one command "
                            "(after a pause; back to back, max_speed limits it)")
    max_speed: float = Field(5.0, gt=0, description="rad/s, fastest a target may move (the safety "
                             "layer's rate limit); 5 rad/s is below the 7 rad/s URDF velocity "
                             "limit (reference/allegro.md §2.2)")
    command_timeout_s: float = Field(0.5, gt=0, description="s without a new command before the "
                                     "loop reports it is holding the last target")
    missed_cycles_fault: int = Field(20, ge=2, description="position periods of listening without "
                                     "a complete set of frames before torques go to zero and the "
                                     "hand faults as silent (20 x 3 ms = 60 ms); time the thread "
                                     "was held up by the host does not count")
    stall_fault_s: float = Field(0.2, gt=0, description="s the control thread may fall behind the "
                                 "stream (a host stall: frames queue, torques are not updated) "
                                 "before the hand faults; a loaded 2-core host held it 60-86 ms")
    connect_timeout_s: float = Field(0.5, gt=0, description="s to wait for HAND_INFO and SERIAL")
    foreign_listen_s: float = Field(0.05, ge=0, description="s to listen at connect for torque "
                                    "frames from another host to this hand id")
    info_poll_s: float = Field(0.1, gt=0, description="s between HAND_INFO polls for the fault "
                               "bits; ROS2 polls every 100 ms (§1.4)")

    @field_validator("kp_pwm", "kd_pwm")
    @classmethod
    def _non_negative(cls, value: Vector16) -> Vector16:
        if any(v < 0 for v in value):
            raise ValueError("gains must be >= 0")
        return value

    @property
    def period(self) -> float:
        """s, one control cycle."""
        return self.position_period_ms / 1000.0
