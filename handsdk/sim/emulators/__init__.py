"""Firmware emulators that speak each device's wire protocol, backed by the MuJoCo world: Allegro CAN, uSkin serial, XELA server, Zaber/GRBL stages."""
