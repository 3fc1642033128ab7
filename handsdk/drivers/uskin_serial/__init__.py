"""uSkin tactile modules on the lab's serial boards: frame format, parser, driver.

``protocol`` (frames, parser; no I/O), ``config`` (pydantic), ``driver`` (``UskinSerialTactileArray``).
"""

from handsdk.drivers.uskin_serial.config import UskinSerialConfig
from handsdk.drivers.uskin_serial.protocol import ParserStats, UskinFrame, UskinParser, encode_frame

__all__ = ["ParserStats", "UskinFrame", "UskinParser", "UskinSerialConfig", "encode_frame"]
