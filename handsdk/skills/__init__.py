"""Skills behind one API (``base.Skill``): posture interpolation, and the learned twist, push and translate."""
