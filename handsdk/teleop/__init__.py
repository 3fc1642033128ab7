"""Teleoperation: a data glove's readings mapped to a robot hand's motors, as the seeds gathered
their demonstrations (seed 000 Sec. III-B, seed 004 Sec. II-B)."""
