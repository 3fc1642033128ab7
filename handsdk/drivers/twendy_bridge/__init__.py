"""twendy-bridge: the TWENDY-ONE hand, skin and fingertip F/T over a small documented UDP protocol
(``docs/protocols/twendy-bridge.md``)."""

from handsdk.drivers.twendy_bridge.driver import (
    BridgeLink,
    HandInUseError,
    TwendyBridgeConfig,
    TwendyBridgeForceTorque,
    TwendyBridgeHand,
    TwendyBridgeSkin,
)

__all__ = ["BridgeLink", "HandInUseError", "TwendyBridgeConfig", "TwendyBridgeForceTorque",
           "TwendyBridgeHand", "TwendyBridgeSkin"]
