"""The rig a command names: ``seed``, a recorded episode, or a rig JSON file.

It sits above both :mod:`handsdk.config` and :mod:`handsdk.replay` (an episode's rig is made
of replay backends, whose configurations are ``config`` models), so neither imports the other.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from handsdk.config import RigConfig, parse_rig_config, seed_rig_config
from handsdk.replay import replay_rig_config


def rig_config_of(spec: str | Path, **sim: Any) -> RigConfig:
    """``seed`` (the seeds' MuJoCo rig, with ``sim`` settings such as ``object``), a recorded
    episode ``.h5`` (served by the replay backends) or a rig JSON file.

    Raises:
        ConfigurationError: a file that does not read or does not validate.
    """
    if str(spec) == "seed":
        return parse_rig_config(seed_rig_config(**sim))
    if str(spec).endswith(".h5"):
        return parse_rig_config(replay_rig_config(str(spec)))
    return parse_rig_config(spec)
