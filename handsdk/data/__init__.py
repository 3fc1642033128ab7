"""Episode store, recorder, datasets and preprocessing (see ``docs/data.md``)."""

from handsdk.data.episode import Episode, EpisodeFormatError, Stream, episode_paths, open_episodes
from handsdk.data.recorder import EpisodeRecording, Recorder
from handsdk.data.writer import EpisodeWriter, StorageError

__all__ = [
    "Episode", "EpisodeFormatError", "EpisodeRecording", "EpisodeWriter", "Recorder",
    "StorageError", "Stream", "episode_paths", "open_episodes",
]
