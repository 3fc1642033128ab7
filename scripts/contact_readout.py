"""How well each sensor says where the object touches the pads at the start grasp, in a world
whose encoders are exact or miss their links (``--encoder-error``).

    python scripts/contact_readout.py --placements 400 --encoder-error 0 0.01 0.02 0.04

For each bound: close the seeds' start grasp (as solved, no guarded close) on the object at
random placements within +-5 mm, read the sensors and where the object touches each pad
(``World.contact_location``: the height along the pad and the angle around it), fit a ridge
read-out on three quarters of the placements and give the held-out RMSE per sensor group. A
group that reads the contact better is one a network can lean on: this is why the ablation of
docs/results.md items 21 and 22 comes out as it does. Placements the grasp does not hold
are counted and left out.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from handsdk.rig import Rig
from handsdk.sim.tasks import place_and_grasp, trial_rig_config, world_of
from handsdk.skills.base import TWIST
from handsdk.skills.correction_map import OffsetEstimator, observation_features
from handsdk.skills.postures.cache import ObjectSpec, PostureCache

PADS = ("index", "thumb")
TARGETS = ("index height, mm", "thumb height, mm", "index angle, deg", "thumb angle, deg")
# columns of correction_map.start_features: taxels of both pads, both wrenches, the 8 joints
TAXELS, WRENCHES, JOINTS = slice(0, 144), slice(144, 156), slice(156, 164)


def centroids(forces: Sequence[npt.NDArray[np.float64]], cells: npt.NDArray[np.int64]) -> npt.NDArray[np.float64]:
    """Per pad: the normal-force-weighted mean taxel (row, column) and the total normal force."""
    out = []
    for f in forces:
        normal = np.clip(f[:, 2], 0.0, None) + 1e-9
        out += [*(cells * normal[:, None]).sum(axis=0) / normal.sum(), normal.sum()]
    return np.array(out)


def sample(placements: int, encoder_error: float, obj: str = "sphere_40", seed: int = 7,
           half_width: float = 0.005) -> tuple[dict[str, npt.NDArray[np.float64]], npt.NDArray[np.float64], int]:
    """Sensor groups (name: (m, k)) and contact locations (m, 4: ``TARGETS``) at the held
    placements, and how many were not held."""
    spec = ObjectSpec.parse(obj)
    postures = PostureCache(grasp_force=None).get(spec, TWIST)
    rng = np.random.default_rng(seed)
    rows, places, missed = [], [], 0
    with Rig.from_config(trial_rig_config(seed, spec.config(), encoder_error)) as rig:
        world = world_of(rig)
        for xy in rng.uniform(-half_width, half_width, (placements, 2)):
            place_and_grasp(rig, postures, (*xy, 0.0))
            where = [world.contact_location(f) for f in PADS]
            if world.is_dropped() or None in where:
                missed += 1
                continue
            obs = rig.observe()
            rows.append(np.r_[observation_features(obs),
                              centroids([obs.tactile[f].forces for f in PADS], world.layout.cells)])
            places.append([w[0] * 1e3 for w in where] + [np.degrees(w[1]) for w in where])  # type: ignore[index]
    x = np.array(rows)
    groups = {"joints": x[:, JOINTS], "F/T": x[:, WRENCHES], "taxels (raw forces)": x[:, TAXELS],
              "taxel centroids": x[:, 164:], "joints + taxel centroids": np.c_[x[:, JOINTS], x[:, 164:]],
              "taxels, F/T and joints": x[:, :164]}
    return groups, np.array(places), missed


def readout_rmse(x: npt.ArrayLike, y: npt.ArrayLike, train_fraction: float = 0.75,
                 ridge: float = 0.3) -> npt.NDArray[np.float64]:
    """Held-out RMSE per column of ``y`` of a ridge regression on standardised ``x``, fitted on
    the first ``train_fraction`` of the rows."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    k = int(train_fraction * len(x))
    if not 0 < k < len(x):
        raise ValueError(f"{len(x)} rows do not split into a fit and a held-out part")
    fitted = OffsetEstimator.from_arrays(x[:k], y[:k], ridge)  # the estimator's own regression
    return np.asarray(np.sqrt(((fitted.predict(x[k:]) - y[k:]) ** 2).mean(axis=0)), dtype=float)


def table(placements: int, bounds: Sequence[float], obj: str, seed: int) -> list[str]:
    lines = []
    for bound in bounds:
        groups, places, missed = sample(placements, bound, obj, seed)
        lines += [f"\nencoder error up to {bound:g} rad ({obj}; {len(places)} held, {missed} not):", "",
                  "| read from | " + " | ".join(TARGETS) + " |", "|---" * (len(TARGETS) + 1) + "|",
                  "| (spread: s.d.) | " + " | ".join(f"{v:.2f}" for v in places.std(axis=0)) + " |"]
        lines += [f"| {name} | " + " | ".join(f"{v:.2f}" for v in readout_rmse(x, places)) + " |"
                  for name, x in groups.items()]
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--placements", type=int, default=400, help="random placements per bound")
    p.add_argument("--encoder-error", type=float, nargs="+", default=[0.0, 0.02], metavar="RAD")
    p.add_argument("--object", default="sphere_40")
    p.add_argument("--seed", type=int, default=7)
    args = p.parse_args(argv)
    print("\n".join(table(args.placements, args.encoder_error, args.object, args.seed)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
