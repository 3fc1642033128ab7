"""Typed device roles, samples, specs and errors. Imports nothing from drivers/, sim/, replay/."""

from handsdk.interfaces.camera import TactileCamera
from handsdk.interfaces.device import Clock, Device, MonotonicClock, State
from handsdk.interfaces.errors import (
    ConfigurationError,
    DeviceFaultError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    HandsdkError,
    NotActiveError,
    NotConnectedError,
    ProtocolError,
    SafetyLimitError,
)
from handsdk.interfaces.force_torque import ForceTorque
from handsdk.interfaces.hand import Hand
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import (
    CameraImage,
    HandState,
    JointTarget,
    Observation,
    StageState,
    TactileFrame,
    Wrench,
)
from handsdk.interfaces.specs import CameraSpec, HandSpec, StageSpec, StreamMode
from handsdk.interfaces.stage import Stage
from handsdk.interfaces.tactile import RawTactile, TactileArray, TactileCalibration

__all__ = [
    "CameraImage", "CameraSpec", "Clock", "ConfigurationError", "Device", "DeviceFaultError",
    "DeviceNotFoundError", "DeviceTimeoutError", "ForceTorque", "Hand", "HandSpec", "HandState",
    "HandsdkError", "JointTarget", "MonotonicClock", "NotActiveError", "NotConnectedError",
    "Observation", "ProtocolError", "RawTactile", "SafetyLimitError", "Stage", "StageSpec",
    "StageState", "State", "StreamMode", "TactileArray", "TactileCalibration", "TactileCamera",
    "TactileFrame", "TactileLayout", "Wrench",
]
