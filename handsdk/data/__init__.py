"""Episode store, recorder, datasets and preprocessing (see ``docs/data.md``)."""

from handsdk.data.episode import Episode, Stream, episode_paths, open_episodes
from handsdk.data.errors import (
    EpisodeCorruptError,
    EpisodeEmptyError,
    EpisodeFormatError,
    RecordingError,
    StorageError,
)
from handsdk.data.recorder import EpisodeRecording, Recorder
from handsdk.data.writer import EpisodeWriter

__all__ = [
    "Episode", "EpisodeCorruptError", "EpisodeEmptyError", "EpisodeFormatError", "EpisodeRecording",
    "EpisodeWriter", "Recorder", "RecordingError", "StorageError", "Stream", "episode_paths", "open_episodes",
]
