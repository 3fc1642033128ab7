"""Rigs and episodes as rerun recordings (https://rerun.io): joints, taxel maps, F/T arrows,
stage and camera images on one timeline, ``time`` (s, the rig's clock or the recorded
timestamps).

Entities::

    hand/position            Scalars, one series per joint (rad)
    hand/target              Scalars, the target sent after safety (rad)
    tactile/<name>/normal    Image, the normal force of each taxel on the layout's grid (N)
    tactile/<name>/forces    Tensor (row, col, axis): x, y shear and z normal force per cell (N)
    force_torque/<name>/force   Arrows3D, the force vector (N)
    force_torque/<name>/wrench  Scalars fx fy fz (N), tx ty tz (N*m)
    stage/position           Scalars x y z (m)
    camera/<name>            Image (RGB)

A live rig is read through its device interfaces (:meth:`RerunLog.rig`), so the same logging
serves MuJoCo, hardware and replay; an episode is logged sample by sample at each device's own
timestamps (:func:`log_episode`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from handsdk.extras import missing_extra
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout

if TYPE_CHECKING:
    from handsdk.data.episode import Episode
    from handsdk.interfaces import Observation
    from handsdk.rig import Rig

__all__ = ["TIMELINE", "RerunLog", "entity_paths", "log_episode"]

TIMELINE = "time"
APPLICATION = "handsdk"


def _rerun() -> Any:
    try:
        import rerun
    except ImportError as err:
        raise missing_extra("rerun", "rerun recordings (--rerun, handsdk view)") from err
    return rerun


class RerunLog:
    """One rerun recording, written to a file (``save``) or sent to a viewer it starts (``spawn``)."""

    def __init__(self, save: Path | None = None, spawn: bool = False, name: str = APPLICATION) -> None:
        if save is None and not spawn:
            raise ConfigurationError("a rerun log needs a file to save to or a viewer to spawn")
        self.rr = _rerun()
        self.stream = self.rr.RecordingStream(name)
        if save is not None:
            save.parent.mkdir(parents=True, exist_ok=True)
            self.stream.save(str(save))
        else:
            self.stream.spawn()
        self.save_path = save

    def at(self, t: float) -> None:
        """Log what follows at ``t`` s."""
        self.stream.set_time(TIMELINE, duration=float(t))

    def hand(self, positions: npt.ArrayLike) -> None:
        self.stream.log("hand/position", self.rr.Scalars(np.asarray(positions, dtype=np.float64)))

    def target(self, positions: npt.ArrayLike) -> None:
        self.stream.log("hand/target", self.rr.Scalars(np.asarray(positions, dtype=np.float64)))

    def tactile(self, name: str, forces: npt.ArrayLike, layout: TactileLayout) -> None:
        """(n_taxels, 3) N on ``layout``'s grid: the normal force as an image, all three as a tensor."""
        grid = np.moveaxis(layout.to_grid(forces), -3, -1)  # (rows, cols, 3)
        self.stream.log(f"tactile/{name}/normal", self.rr.Image(grid[..., 2].astype(np.float32)))
        self.stream.log(f"tactile/{name}/forces",
                        self.rr.Tensor(grid.astype(np.float32), dim_names=("row", "col", "axis")))

    def wrench(self, name: str, force: npt.ArrayLike, torque: npt.ArrayLike) -> None:
        f = np.asarray(force, dtype=np.float64)
        self.stream.log(f"force_torque/{name}/force", self.rr.Arrows3D(origins=[[0.0, 0.0, 0.0]], vectors=[f]))
        self.stream.log(f"force_torque/{name}/wrench", self.rr.Scalars(np.concatenate([f, np.asarray(torque)])))

    def stage(self, position: npt.ArrayLike) -> None:
        self.stream.log("stage/position", self.rr.Scalars(np.asarray(position, dtype=np.float64)))

    def camera(self, name: str, image: npt.NDArray[np.uint8]) -> None:
        self.stream.log(f"camera/{name}", self.rr.Image(image))

    def observation(self, obs: Observation, layouts: dict[str, TactileLayout]) -> None:
        """One control step's samples at its time (``layouts``: each tactile array's)."""
        self.at(obs.time)
        self.hand(obs.hand.positions)
        for name, frame in obs.tactile.items():
            self.tactile(name, frame.forces, layouts[name])
        for name, w in obs.wrenches.items():
            self.wrench(name, w.force, w.torque)

    def rig(self, rig: Rig) -> None:
        """Read every device of ``rig`` through its interface and log it at the rig's time."""
        self.observation(rig.observe(), {name: arr.layout for name, arr in rig.tactile.items()})
        try:
            stage = rig.stage
        except ConfigurationError:  # a rig without a stage
            pass
        else:
            self.stage(stage.read().position)
        for name, cam in rig.cameras.items():
            self.camera(name, cam.read().image)

    def close(self) -> None:
        self.stream.flush()
        self.stream.disconnect()


def log_episode(episode: Episode, log: RerunLog) -> None:
    """Every recorded sample of ``episode`` at its own timestamp, and the targets sent at the steps."""
    for path, stream in episode.streams.items():
        role, name = stream.attrs.get("role", path), path.split("/")[-1]
        layout = stream.layout if role == "tactile" else None
        for row, t in enumerate(stream.time):
            log.at(t)
            f = {key: values[row] for key, values in stream.fields.items()}
            if role == "hand":
                log.hand(f["positions"])
            elif layout is not None:
                log.tactile(name, f["forces"], layout)
            elif role == "force_torque":
                log.wrench(name, f["force"], f["torque"])
            elif role == "stage":
                log.stage(f["position"])
            elif role == "camera":
                log.camera(name, f["image"])
    steps = episode.steps
    for t, action, sent in zip(steps.time, steps.action, steps.has_action, strict=True):
        if sent:
            log.at(t)
            log.target(action)


def entity_paths(recording: Path) -> set[str]:
    """The entity paths a saved recording (``.rrd``) holds, read back with rerun's own reader."""
    rr = _rerun()
    return {chunk.entity_path for chunk in rr.chunk.RrdReader(recording).stream()}
