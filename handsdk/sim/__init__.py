"""The MuJoCo world (``world.World``), its entities, tactile model, sim backends, rendering, posture solver and firmware emulators."""
