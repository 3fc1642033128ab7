"""Serial XYZ stages: Zaber ASCII and GRBL protocols (``zaber``, ``grbl``), ``XyzSerialStage``."""
