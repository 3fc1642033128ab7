"""``handsdk record``: record episodes from any rig into a folder of HDF5 files.

    handsdk record --rig seed --out runs/hold --episodes 3 --seconds 4 --task twist --task-parameter -1
    handsdk record --rig my_rig.json --controller mypkg.skills:TwistSkill --out runs/twist
    handsdk record --rig runs/hold/episode_000000.h5 --controller recorded --out runs/copy  # replay

    handsdk record --rig seed --controller pretrained:twist_push --object sphere_40 --task twist --out runs/learned

``--rig`` is ``seed`` (the seeds' MuJoCo rig, holding the ``--object``: default sphere_40), a rig configuration
JSON, or a recorded episode (served by the replay backends). ``--controller`` takes the names of
every command that runs a controller (:mod:`handsdk.controllers`): ``hold`` (hold the posture),
``sine`` (a small sinusoid on the active joints, for exercising the pipeline), ``recorded`` (on
a replay rig: resend the recorded actions), ``interpolation``, ``pretrained:NAME``,
``pretrained-map`` or a saved controller (run between the ``--object``'s postures for
``--task``), or ``module:attr`` naming a Skill class or a function ``obs -> JointTarget``.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from handsdk.cli._options import (
    DEFAULT_OBJECT,
    add_controller_argument,
    add_object_argument,
    add_postures_arguments,
    add_view_arguments,
    live_view,
)

if TYPE_CHECKING:
    from handsdk.skills.base import Skill

logger = logging.getLogger(__name__)


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("record", help="record episodes from a rig", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rig", default="seed", help="seed | rig config JSON | episode .h5 (replay)")
    p.add_argument("--out", required=True, type=Path, help="folder for the episode files")
    p.add_argument("--episodes", type=int, default=1)
    length = p.add_mutually_exclusive_group()
    length.add_argument("--steps", type=int, help="control steps per episode")
    length.add_argument("--seconds", type=float, default=4.0, help="s per episode (seed 002: 4 s)")
    add_controller_argument(p, "hold")
    p.add_argument("--task", default="", help="task name, e.g. twist")
    p.add_argument("--task-parameter", type=float, default=0.0, help="seed 002: twist -1, push +1")
    add_object_argument(p, None)
    add_postures_arguments(p)
    p.add_argument("--stage-offset-mm", type=float, nargs=3, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "Z"),
                   help="object offset set by the stage (recorded)")
    p.add_argument("--flush-every-s", "--flush-every", type=float, default=1.0, dest="flush_every",
                   help="s; the most a crash can lose")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    add_view_arguments(p)
    p.set_defaults(handler=run)


def controller_skill(args: argparse.Namespace, rig: Any, task: str | float) -> Skill:
    """The ``--controller`` skill, on the ``--object``'s postures for ``task`` where it needs them."""
    from handsdk.controllers import needs_postures, resolve
    from handsdk.skills.postures.cache import ObjectSpec, PostureCache

    postures = None
    if needs_postures(args.controller):
        obj = args.object or ObjectSpec.parse(DEFAULT_OBJECT)
        postures = PostureCache(files=args.postures, grasp_force=args.grasp_force).get(obj, task)
    return resolve(args.controller, postures, rig=rig)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from handsdk.controllers import as_policy, check_name
    from handsdk.data import Recorder
    from handsdk.data.recorder import check_lengths
    from handsdk.named_rigs import rig_config_of
    from handsdk.rig import Rig
    from handsdk.skills.base import TASKS

    check_name(args.controller)  # before any rig or folder
    check_lengths(args.episodes, args.steps, args.seconds, args.flush_every)
    show = not args.quiet and sys.stderr.isatty()
    paths = []
    task = args.task if args.task in TASKS else args.task_parameter
    obj = None if args.object is None else args.object.config()
    with live_view(args) as view, \
            Rig.from_config(rig_config_of(args.rig, **({} if obj is None else {"object": obj.model_dump()}))) as rig:
        view.watch(rig)
        n_steps = args.steps if args.steps is not None else max(1, round(args.seconds / rig.period))
        first = controller_skill(args, rig, task)  # one that does not resolve stops here, before any file
        with Recorder(rig, args.out, flush_every_s=args.flush_every, progress=show) as recorder:
            for k in tqdm(range(args.episodes), desc="episodes", unit="ep", disable=not show):
                policy = as_policy(first if k == 0 else controller_skill(args, rig, task), task)
                paths.append(recorder.run_episode(
                    policy, n_steps, task=args.task, task_parameter=args.task_parameter,
                    object=obj, stage_offset=[v / 1000 for v in args.stage_offset_mm],
                    controller=args.controller,
                ))
    for path in paths:
        print(path)
    return 0
