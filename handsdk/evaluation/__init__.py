"""The papers' evaluation protocols in simulation (success, grid, sweep, untrained objects), their
reports and statistics, and the interpolation baseline reused from an earlier run."""
