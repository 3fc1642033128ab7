"""Replay backends: recorded episodes served through the device interfaces, on recorded time."""

from handsdk.replay.backends import (
    ActionComparison,
    ReplayConfig,
    ReplayForceTorque,
    ReplayHand,
    ReplayStage,
    ReplayTactileArray,
    ReplayTactileCamera,
    replay_rig_config,
)
from handsdk.replay.source import ReplaySource
from handsdk.replay.timebase import ReplayTimebase

__all__ = [
    "ActionComparison", "ReplayConfig", "ReplayForceTorque", "ReplayHand", "ReplaySource",
    "ReplayStage", "ReplayTactileArray", "ReplayTactileCamera", "ReplayTimebase", "replay_rig_config",
]
