"""Hardware backends: ``allegro_can``, ``uskin_serial``, ``xela_ws``, ``xyz_stage``; shared transport helpers ``_can``, ``_serial``."""
