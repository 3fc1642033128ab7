"""The papers' evaluation protocols in simulation: episodes, outcomes, sweeps."""
