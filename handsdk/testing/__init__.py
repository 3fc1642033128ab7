"""The conformance kit: one check per interface, run against every backend.

The project's tests run it against the sim, replay and emulator-backed drivers; users run the
same checks against their own hardware with ``handsdk check ...``. Fakes that users need for
their own tests live in :mod:`handsdk.testing.fakes`.

- :func:`check_hand` (``handsdk.testing.hand``) takes a hand and returns a ``HandReport`` of
  every named check (``report.raise_if_failed()`` to fail a test);
- :func:`check_tactile_array`, :func:`check_force_torque`, :func:`check_stage`,
  :func:`check_camera` take a factory
  (some checks need a fresh, unconnected device) and raise :class:`ConformanceError` at the
  first broken promise, naming the check.

All take ``advance``: how to let time pass between reads (``rig.tick`` on a simulated or replayed
rig; nothing or a sleep on hardware).
"""

from handsdk.testing.camera import check_camera
from handsdk.testing.force_torque import ConformanceError, check_force_torque
from handsdk.testing.hand import HandReport, check_hand
from handsdk.testing.stage import check_stage
from handsdk.testing.tactile import check_tactile_array

__all__ = ["ConformanceError", "HandReport", "check_camera", "check_force_torque", "check_hand", "check_stage",
           "check_tactile_array"]
