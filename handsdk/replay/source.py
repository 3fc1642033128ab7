"""One replayed episode shared by every replay device of a rig, and its timebase.

Devices look their samples up here by stream path and the rig's current (recorded) time: the
newest sample stamped at or before now, as a live device returns its newest sample.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from handsdk.backends import RigResources
from handsdk.data.episode import Episode, Stream
from handsdk.interfaces.errors import ConfigurationError
from handsdk.replay.timebase import ReplayTimebase


class ReplaySource:
    """An opened episode plus the timebase that walks its steps."""

    def __init__(self, episode: Episode) -> None:
        self.episode = episode
        self.timebase = ReplayTimebase(episode.steps.time)

    @classmethod
    def shared(cls, path: str | Path, resources: RigResources) -> ReplaySource:
        """The rig's source for ``path`` (opened once), installing its timebase as the rig's."""
        key = f"replay:{Path(path).resolve()}"
        source: ReplaySource = resources.get_or_create(key, lambda: cls(Episode.open(path).require_steps("replay")))
        if resources.timebase is None:
            resources.timebase = source.timebase
        return source

    def stream(self, path: str, label: str) -> Stream:
        try:
            return self.episode.streams[path]
        except KeyError as err:
            raise ConfigurationError(
                f"{label}: episode {self.episode.path.name} has no stream {path!r}; it has "
                f"{', '.join(sorted(self.episode.streams))}"
            ) from err

    def row(self, stream: Stream) -> int:
        """Row of ``stream`` current at the timebase's time.

        At a recorded step, the row the controller saw at that step; between or past steps, the
        newest sample at or before now.
        """
        tb = self.timebase
        if not tb.is_finished:
            rows = self.episode.steps.index.get(stream.path)
            if rows is not None and rows[tb.step] >= 0:
                return int(rows[tb.step])
        return stream.row_at(tb.now())

    def fields(self, stream: Stream) -> tuple[float, dict[str, Any]]:
        """(timestamp, field -> row values) of the current sample."""
        i = self.row(stream)
        return float(stream.time[i]), {k: np.array(v[i]) for k, v in stream.fields.items()}
