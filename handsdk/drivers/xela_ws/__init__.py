"""XELA uSkin through xela_server's websocket: JSON parsing (``protocol``), ``XelaWsTactileArray``."""
