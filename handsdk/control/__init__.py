"""Control below the skills: PD law, posture interpolation, safety (limits, rates, watchdogs)."""
