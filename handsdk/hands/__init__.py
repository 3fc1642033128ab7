"""Published facts about the supported hands (limits, gains, kinematics), as data."""
