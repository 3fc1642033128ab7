"""The MJCF parts of the scene, each building its own fragment: hand, fingertip, F/T sensor, objects, stage."""
