"""``handsdk roll-stick``: seed 003's protocols on the shipped roll-stick model, in MuJoCo.

    handsdk roll-stick table2 --runs 10          # relative probability ratios 1.0 .. 0.4
    handsdk roll-stick table3 --runs 5           # the same on the long stick, cable, hex key
    handsdk roll-stick angle regulate plan skill --runs 10

``table1`` prints the test errors stored in the shipped models' cards (the training script
computes them). Needs an OpenGL context for the Digit renders (``MUJOCO_GL=egl``).
"""

from __future__ import annotations

import argparse
import json
import os

PROTOCOLS = ("table1", "table2", "table3", "angle", "regulate", "plan", "skill")
NOVEL = ("long_stick", "cable", "hex_key")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("roll-stick", help="seed 003's roll-stick protocols on the shipped model (MuJoCo)")
    p.add_argument("protocols", nargs="+", choices=PROTOCOLS, help="which tables and experiments to run")
    p.add_argument("--runs", type=int, default=10, help="runs per ratio / experiment (seed 003: 50, 30)")
    p.add_argument("--steps", type=int, default=5, help="moves of pose regulation (seed 003: 5)")
    p.add_argument("--seed", type=int, default=1000, help="of the start states (the data used 0)")
    p.add_argument("--mode", default="refine", choices=("one-step", "refine", "plan"), help="the skill's choice")
    p.add_argument("--objects", nargs="+", default=list(NOVEL), choices=NOVEL, help="table3's objects")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    import torch

    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.roll_stick import evaluation as protocols
    from handsdk.roll_stick.choice import ActionChooser
    from handsdk.roll_stick.data import put_back
    from handsdk.roll_stick.planner import BeamPlanner
    from handsdk.roll_stick.scene import RollScene
    from handsdk.roll_stick.weights import load_dynamics, read_dynamics_card, shipped_dynamics_path
    from handsdk.skills.roll_stick import GraspLostError, RollGoal, RollStick

    if args.runs < 1:
        raise ConfigurationError("--runs must be at least 1")
    torch.set_num_threads(1)
    model, card = load_dynamics(shipped_dynamics_path("dynamics"))
    chooser = ActionChooser(model, card.action_array(), card.grasp_strength)
    scene = RollScene("stick")
    out: dict[str, object] = {}
    for name in args.protocols:
        if name == "table1":
            out[name] = {shipped: read_dynamics_card(shipped_dynamics_path(shipped)).metrics
                         for shipped in ("dynamics", "dynamics_torque")}
        elif name == "table2":
            out[name] = protocols.ratio_test(scene, chooser, args.runs, seed=args.seed)
        elif name == "table3":
            out[name] = {obj: protocols.ratio_test(RollScene(obj), chooser, args.runs, seed=args.seed)
                         for obj in args.objects}
        elif name == "angle":
            out[name] = protocols.angle_test(scene, chooser, args.runs, seed=args.seed)
        elif name == "regulate":
            out[name] = {mode: protocols.pose_regulation(scene, chooser, args.runs, args.steps, refine=mode == "refine",
                                                         seed=args.seed) for mode in ("one-step", "refine")}
        elif name == "plan":
            out[name] = {"one-step": protocols.pose_regulation(scene, chooser, args.runs, args.steps, seed=args.seed),
                         "beam": protocols.pose_regulation(scene, chooser, args.runs, args.steps,
                                                           planner=BeamPlanner(chooser), seed=args.seed)}
        elif name == "skill":
            rng = __import__("numpy").random.default_rng(args.seed)
            results = []
            for _ in range(args.runs):
                put_back(scene, card.action_array(), rng)
                skill = RollStick(chooser, lambda: scene.read().contact, mode=args.mode, max_moves=args.steps)
                try:
                    reason, reading = protocols.run_skill(scene, skill, RollGoal(0.0, 0.0))
                    results.append({"reason": reason.value, "error_mm": skill.error_mm(reading.contact),
                                    "truth_mm": float(abs(complex(*scene.object_in_gel())))})
                except GraspLostError:
                    results.append({"reason": "grasp lost"})
            out[name] = results
        print(json.dumps({name: out[name]}, default=float))
    scene.close()
    return 0
