"""The Allegro Hand V4 over CAN: protocol codec, configuration and driver (``hand.allegro_can``)."""

from handsdk.drivers.allegro_can.config import AllegroCanConfig
from handsdk.drivers.allegro_can.driver import AllegroCanHand, Diagnostics, HandInUseError

__all__ = ["AllegroCanConfig", "AllegroCanHand", "Diagnostics", "HandInUseError"]
