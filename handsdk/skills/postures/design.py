"""Design the start and goal postures for an object, and measure where each task leaves it.

The seeds predefine start and goal postures per object by hand. We state them as pinch goals
(where each pad touches the object, :class:`~handsdk.sim.grasp_postures.PinchGoal`) and solve the
kinematics; each goal is solved so that the straight joint-space path from the start keeps the
pinch, which is what makes posture interpolation roll the object instead of dropping it. A
centred reference trial of each task then records the final contacts that outcomes are judged
against. ``handsdk postures`` writes the result as the JSON data the skills load.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from handsdk.config import seed_rig_config
from handsdk.hands import allegro
from handsdk.interfaces.errors import HandsdkError
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig, SimConfig
from handsdk.sim.grasp_postures import PadContact, PinchGoal, PinchSolver
from handsdk.sim.tasks import run_episode
from handsdk.skills.base import PUSH, TRANSLATE, TWIST
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures, postures_name


class PostureDesignError(HandsdkError, RuntimeError):
    """No postures can be designed for an object: every task's centred reference trial drops it."""


# Bumped whenever designs change, so cached designs of an older version are not reused.
DESIGN_VERSION = 3  # 3: the cylinder lies along x

# A natural index-thumb pinch to start the solver from (index flexed at the MCP, thumb opposed).
NATURAL = allegro.HOME.copy()
NATURAL[list(allegro.INDEX + allegro.THUMB)] = [0.0, 1.3, 0.5, 0.0, 1.3, 0.0, 0.4, -0.1]


@dataclass(frozen=True)
class TaskDesign:
    """Pinch goals of the seeds' motions for one object (heights m, angles rad on the pads).

    start: object at the top (tip end) of both pads, index above it (seed 002 Fig. 4).
    twist: rolled to the side of the index pad, thumb from below to its side (seed 001 Fig. 5 b-1).
    push: rolled from the top of both pads to their bottom (seed 002 Sec. IV-A).
    translate: moved sideways across both pads (the object's own postures, from the same start):
        seed 001 Fig. 5 b-2 keeps both pads perpendicular to gravity throughout. This hand's
        index and thumb cannot pinch with horizontal pads (the solver leaves 0.5-0.8 of residual
        for any horizontal normal, against 0.25-0.4 for the seed 002 goals), so here the pads keep
        the start's orientation (index from above) and the contacts roll around them, index
        towards +y of its pad and thumb towards -y: the object moves sideways (16 mm in the
        centred reference trial).
    """

    start: tuple[PadContact, PadContact] = (PadContact(0.007, 0.0), PadContact(0.005, 0.0))
    twist: tuple[PadContact, PadContact] = (PadContact(0.002, 1.0), PadContact(0.0, 0.0))
    push: tuple[PadContact, PadContact] = (PadContact(-0.002, 0.0), PadContact(-0.002, 0.0))
    translate: tuple[PadContact, PadContact] = (PadContact(0.007, 0.5), PadContact(0.005, -0.3))
    squeeze: float = 0.004  # m past touching, shared by both pads: about 0.3 N of grip
    # rad kept inside every index/thumb joint limit. The pinch pulls the solution onto the limits
    # (index MCP flexed, distal joints stretched); a goal on a limit leaves a controller no room to
    # correct an off-centre grasp in that direction (objects towards the fingertips' tips could
    # not be brought back with no margin; with 0.3 rad the adaptive demonstrator, 0.7 mm aim and
    # 12 tries, brings back 33 of 40 offsets within +-5 mm, against 28 with none).
    joint_margin: float = 0.3
    pregrasp_open: float = 0.25  # rad each on index j1 and thumb j2
    # rad the start grasp flexes index j1 and thumb j2 past the solved pinch (pregrasp with it;
    # the goals stay those solved from the pinch): the solved squeeze lets an object placed
    # towards the base of the index pad slip out as the stage lets go, a firmer start holds it.
    # The shipped postures use 0: the shipped network and the correction map were trained on
    # the solved start.
    start_flex: float = 0.0
    # N each pad is pressed to before the stage lets go (Postures.grasp_force: the close flexes
    # on only where the pads do not press yet); None: the start as solved, as shipped.
    grasp_force: float | None = None
    duration: float = 4.0  # s; seed 002: 400 steps at 100 Hz


def solve_postures(obj: ObjectConfig, design: TaskDesign = TaskDesign(), name: str = "",
                   translate: bool = False) -> Postures:
    """Solve start, twist and push postures (or, with ``translate``, the start and the translate
    goal at task parameter 0); final contacts not yet measured."""
    from handsdk.sim.world import World

    solver = PinchSolver(World(SimConfig.ideal(object=obj)).model)
    radius = obj.size / 2
    down = (0.0, 0.0, -1.0)  # the index pad faces down at the start: the index is above the object
    start_goal = PinchGoal(*design.start, radius=radius, squeeze=design.squeeze, index_normal=down)
    start, _ = solver.solve(start_goal, NATURAL, regularise=0.05, margin=design.joint_margin)
    tasks = ({TRANSLATE: PinchGoal(*design.translate, radius=radius, squeeze=design.squeeze, index_normal=down)}
             if translate else
             {tau: PinchGoal(*contacts, radius=radius, squeeze=design.squeeze)
              for tau, contacts in ((TWIST, design.twist), (PUSH, design.push))})
    goals = {tau: solver.solve(goal, start, regularise=0.01, path_from=(start, start_goal),
                               margin=design.joint_margin)[0]
             for tau, goal in tasks.items()}
    closing = list(allegro.CLOSING_JOINTS)
    start[closing] += design.start_flex
    start = np.clip(start, allegro.LOWER, allegro.UPPER)
    pregrasp = start.copy()
    pregrasp[closing] -= design.pregrasp_open
    pregrasp = np.clip(pregrasp, allegro.LOWER, allegro.UPPER)
    object_name = name or f"{obj.shape}_{round(obj.size * 1000)}"
    return Postures(name=postures_name(object_name, "translate" if translate else "twist"),
                    pregrasp=pregrasp, start=start,
                    goals=goals, final_contacts={t: np.zeros((2, 2)) for t in goals},
                    duration=design.duration, grasp_force=design.grasp_force,
                    # the design's name as postures files (and their digests) have always recorded it
                    source="handsdk.evaluation.posture_design (pinch goals solved on the MuJoCo "
                           "model; final contacts from the centred reference trial)"
                    + (f"; start grasp flexed {design.start_flex:g} rad further on index j1 and thumb j2"
                       if design.start_flex else ""))


def measure_final_contacts(postures: Postures, obj: ObjectConfig) -> Postures:
    """Run the centred reference trial of each task and store where it left the contacts.

    A task whose reference trial drops the object loses its goal (a cube does not roll, so it
    has no twist; its push stays), and the postures' ``source`` says so.

    Raises:
        PostureDesignError: every task's reference trial dropped the object.
    """
    finals, dropped = {}, []
    with Rig.from_config(seed_rig_config(object=obj.model_dump())) as rig:
        for tau in postures.goals:
            outcome = run_episode(rig, InterpolationSkill(postures), postures, tau)
            if outcome.dropped:
                dropped.append(tau)
                continue
            finals[tau] = np.array(outcome.final_contacts)
    if not finals:
        raise PostureDesignError(f"the centred reference trial of every task ({', '.join(map(str, dropped))})"
                           " dropped the object")
    source = postures.source + (f"; {no_goal_note(dropped)}" if dropped else "")
    return replace(postures, goals={t: g for t, g in postures.goals.items() if t in finals},
                   final_contacts=finals, source=source)


def no_goal_note(tasks: Iterable[float]) -> str:
    """What the postures say of the tasks :func:`measure_final_contacts` left without a goal."""
    return f"no goal at task {', '.join(f'{t:+g}' for t in tasks)}: its centred reference trial dropped the object"


def design(obj: ObjectConfig, task_design: TaskDesign = TaskDesign(), translate: bool = False) -> Postures:
    """The object's twist-push postures (or its translate postures), solved and measured."""
    return measure_final_contacts(solve_postures(obj, task_design, translate=translate), obj)
