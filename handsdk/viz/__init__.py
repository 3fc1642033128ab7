"""Watching a rig or an episode: MuJoCo's own viewer (:mod:`handsdk.viz.viewer`), rerun
recordings of any rig or episode (:mod:`handsdk.viz.rerun_log`), and :class:`LiveView`, which
attaches both to the rigs a command runs (:mod:`handsdk.viz.live`). rerun is an optional
extra (``pip install 'handsdk[viz]'``)."""

from handsdk.viz.live import LiveView

__all__ = ["LiveView"]
