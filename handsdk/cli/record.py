"""``handsdk record``: record episodes from any rig into a folder of HDF5 files.

    handsdk record --rig seed --out runs/hold --episodes 3 --seconds 4 --task twist --task-parameter -1
    handsdk record --rig my_rig.json --controller mypkg.skills:TwistSkill --out runs/twist
    handsdk record --rig runs/hold/episode_000000.h5 --controller recorded --out runs/copy  # replay

``--rig`` is ``seed`` (the seeds' MuJoCo rig), a rig configuration JSON, or a recorded episode
(served by the replay backends). ``--controller`` is ``hold`` (hold the posture), ``sine`` (a
small sinusoid on index and thumb, for exercising the pipeline), ``recorded`` (on a replay rig:
resend the recorded actions) or ``module:attr`` naming a Skill class (``reset(obs, task)``,
``step(obs) -> JointTarget``) or a function ``obs -> JointTarget``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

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
    p.add_argument("--controller", default="hold", help="hold | sine | recorded | module:attr")
    p.add_argument("--task", default="", help="task name, e.g. twist")
    p.add_argument("--task-parameter", type=float, default=0.0, help="seed 002: twist -1, push +1")
    p.add_argument("--object", default="{}", help="JSON describing the object")
    p.add_argument("--stage-offset", type=float, nargs=3, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "Z"),
                   help="m, object offset set by the stage")
    p.add_argument("--flush-every", type=float, default=1.0, help="s; the most a crash can lose")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(handler=run)


def build_rig(spec: str) -> Any:
    """A rig from ``seed``, a config JSON, or an episode file (replay)."""
    from handsdk.config import seed_rig_config
    from handsdk.rig import Rig

    if spec == "seed":
        return Rig.from_config(seed_rig_config())
    if spec.endswith(".h5"):
        from handsdk.replay import replay_rig_config

        return Rig.from_config(replay_rig_config(spec))
    return Rig.from_config(spec)


Controller = Callable[[Any], Any]


def load_controller(name: str, rig: Any, task_parameter: float = 0.0) -> Controller:
    """The policy ``obs -> JointTarget`` named on the command line (see the module docstring)."""
    from handsdk.interfaces import JointTarget
    from handsdk.interfaces.hand import hold_target

    if name == "hold":
        held: list[Any] = []

        def hold(obs: Any) -> Any:
            if not held:
                held.append(hold_target(obs.hand))
            return held[0]

        return hold
    if name == "sine":
        active = list(rig.hand.spec.active_joints)

        def sine(obs: Any) -> Any:
            if not hasattr(sine, "q0"):
                sine.q0 = np.array(obs.hand.positions)  # type: ignore[attr-defined]
            q = np.array(sine.q0)  # type: ignore[attr-defined]
            q[active] += 0.1 * np.sin(2 * np.pi * 0.5 * obs.time)
            return JointTarget(q, timestamp=obs.time)

        return sine
    if name == "recorded":
        from handsdk.replay import ReplayHand

        if not isinstance(rig.hand, ReplayHand):
            raise SystemExit("--controller recorded needs a replay rig (--rig EPISODE.h5)")
        timebase, actions = rig.hand.timebase, rig.hand.episode

        def recorded(obs: Any) -> Any:
            k = timebase.step
            a = actions.steps.action[k]
            return JointTarget(a if actions.steps.has_action[k] else obs.hand.positions, timestamp=obs.time)

        return recorded
    module_name, _, attr = name.partition(":")
    if not attr:
        raise SystemExit(f"unknown controller {name!r}: use hold, sine, recorded or module:attr")
    target = getattr(importlib.import_module(module_name), attr)
    if isinstance(target, type):
        skill = target()
        started: list[bool] = []

        def step(obs: Any) -> Any:
            if not started:
                skill.reset(obs, task=task_parameter)
                started.append(True)
            return skill.step(obs)

        return step
    return target  # type: ignore[no-any-return]


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from handsdk.data import Recorder

    show = not args.quiet and sys.stderr.isatty()
    paths = []
    with build_rig(args.rig) as rig:
        n_steps = args.steps if args.steps is not None else round(args.seconds / rig.period)
        with Recorder(rig, args.out, flush_every_s=args.flush_every, progress=show) as recorder:
            for _ in tqdm(range(args.episodes), desc="episodes", unit="ep", disable=not show):
                policy = load_controller(args.controller, rig, args.task_parameter)
                paths.append(recorder.run_episode(
                    policy, n_steps, task=args.task, task_parameter=args.task_parameter,
                    object=json.loads(args.object), stage_offset=args.stage_offset,
                    controller=args.controller,
                ))
    for path in paths:
        print(path)
    return 0
