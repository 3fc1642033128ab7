"""Tactile processing beyond the interface: drift tracking, dead-taxel masks, per-taxel calibration
files, CNN grids. Pure numpy over :class:`~handsdk.interfaces.layout.TactileLayout` and
:class:`~handsdk.interfaces.tactile.TactileCalibration`; imports nothing from drivers/ or sim/.
"""

from handsdk.tactile.calibration import fit_counts_per_newton, load_calibration, save_calibration
from handsdk.tactile.drift import DriftTracker
from handsdk.tactile.grid import frames_to_grids, grid_mask
from handsdk.tactile.masks import dead_taxels_from_indices, find_dead_taxels

__all__ = [
    "DriftTracker", "dead_taxels_from_indices", "find_dead_taxels", "fit_counts_per_newton",
    "frames_to_grids", "grid_mask", "load_calibration", "save_calibration",
]
