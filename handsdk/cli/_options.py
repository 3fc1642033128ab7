"""The options several commands share, each defined once: the controller (one vocabulary,
:mod:`handsdk.controllers`), the object (``sphere_40``, or shape and size in mm: ``cylinder:35``),
and the simulated trials' options (:func:`add_trial_options`: the offsets' square, the postures
and the grasp force, the encoder error and the torch threads). Units are in the flag names; the
names they replaced stay as aliases.

>>> parser = argparse.ArgumentParser()
>>> add_object_argument(parser)
>>> parser.parse_args(["--object", "cylinder:35"]).object
ObjectSpec(shape='cylinder', size=0.035)
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from handsdk.controllers import KNOWN
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import MAX_ENCODER_ERROR
from handsdk.skills.grasp import GRASP_FORCE

if TYPE_CHECKING:
    from pydantic import BaseModel

    from handsdk.skills.postures.cache import ObjectSpec
    from handsdk.sweeps import SweepOptions
    from handsdk.viz import LiveView

M = TypeVar("M", bound="BaseModel")

DEFAULT_OBJECT = "sphere_40"  # the seeds' object
OBJECT_FORMS = "a name <shape>_<mm> or <shape>:<mm> (sphere, cylinder, egg, cube; 20-60 mm), e.g. sphere_40, cylinder:35"


# ---------------------------------------------------------------------------- value types


def object_spec(text: str) -> ObjectSpec:
    """An object by name or shape and size in mm (:meth:`ObjectSpec.parse`)."""
    from handsdk.skills.postures.cache import ObjectSpec

    try:
        return ObjectSpec.parse(text)
    except ConfigurationError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def task_or_number(text: str) -> str | float:
    """A task by name (twist, push, translate), or a task parameter."""
    try:
        return float(text)
    except ValueError:
        return text


def newtons_or_off(text: str) -> float | None:
    """An argument in N: a finite number > 0, or 0 for off (None)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected newtons >= 0 (0: off), got {text!r}")
    return value or None


def radians_of_error(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value <= MAX_ENCODER_ERROR:  # NaN fails too
        raise argparse.ArgumentTypeError(f"{text} rad is outside [0, {MAX_ENCODER_ERROR}]")
    return value


def thread_count(text: str) -> int:
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise argparse.ArgumentTypeError(f"needs a whole number of threads, at least 1 (got {text!r})")
    return count


def validated(model: type[M], **fields: Any) -> M:
    """``model(**fields)``, a refused field turned into a one-line ConfigurationError naming it."""
    from pydantic import ValidationError

    try:
        return model(**fields)
    except ValidationError as err:
        problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg'].removeprefix('Value error, ')}"
                             for e in err.errors())
        raise ConfigurationError(problems) from err


# ------------------------------------------------------------------------------- options


def add_controller_argument(p: argparse.ArgumentParser, default: str | None = None, *, required: bool = False,
                            repeatable: bool = False, role: str = "the controller to run",
                            aliases: tuple[str, ...] = ()) -> None:
    """``--controller NAME`` (``repeatable``: several, the default then applying to none given); the
    command resolves it (:mod:`handsdk.controllers`) before any work, so a name it does not know
    ends it with one line listing the known ones."""
    p.add_argument("--controller", *aliases, metavar="NAME", required=required,
                   action="append" if repeatable else "store", default=None if repeatable else default,
                   help=f"{role}: {KNOWN}" + (" (repeatable)" if repeatable else "")
                        + "".join(f"; {alias}: its old name" for alias in aliases)
                        + ("" if default is None else f"; default {default}"))


def add_object_argument(p: argparse.ArgumentParser, default: str | None = DEFAULT_OBJECT, *,
                        repeatable: bool = False, aliases: tuple[str, ...] = ()) -> None:
    """``--object NAME`` (``repeatable``: one or more after the flag, read with :func:`objects_of`),
    parsed to an ObjectSpec; the default is parsed only when the command runs."""
    p.add_argument("--object", *aliases, type=object_spec, metavar="OBJECT", dest="objects" if repeatable else "object",
                   nargs="+" if repeatable else None, default=default,
                   help=f"{OBJECT_FORMS}" + ("" if default is None else f" (default {default})"))


def objects_of(args: argparse.Namespace) -> list[ObjectSpec]:
    """A repeatable ``--object``'s objects (argparse parses a default into one, not a list)."""
    return list(args.objects) if isinstance(args.objects, list) else [args.objects]


def add_offset_arguments(p: argparse.ArgumentParser, default_mm: float = 5.0) -> None:
    """``--offset-mm`` (the random offsets' half-width) and ``--centre-mm`` (where they centre)."""
    p.add_argument("--offset-mm", "--half-width", type=float, default=default_mm, metavar="MM",
                   help=f"random initial offsets uniform in +-this in x and y (default {default_mm:g})")
    p.add_argument("--centre-mm", type=float, nargs=2, default=(0.0, 0.0), metavar=("X", "Y"),
                   help="centre of the offsets' square (e.g. -3.75 -3.75 with --offset-mm 1.25: the -x, -y"
                        " corner, where a learner fails)")


def offset_square(args: argparse.Namespace) -> tuple[float, tuple[float, float]]:
    """The offsets' half-width and centre, m."""
    return args.offset_mm / 1000, (args.centre_mm[0] / 1000, args.centre_mm[1] / 1000)


def add_postures_arguments(p: argparse.ArgumentParser) -> None:
    """``--postures FILE`` (repeatable) and ``--grasp-force-n``."""
    p.add_argument("--postures", type=Path, action="append", default=[], metavar="FILE",
                   help="postures JSON (handsdk postures) used instead of the shipped or designed postures it"
                        " names, e.g. sphere_40 (repeatable)")
    p.add_argument("--grasp-force-n", "--grasp-force", type=newtons_or_off, default=GRASP_FORCE, metavar="N",
                   dest="grasp_force",
                   help="the close presses each pad on to N newtons before the stage lets go, where the postures"
                        " set no force of their own (index j1 and thumb j2 flex on only where the pads are"
                        f" lighter). Default {GRASP_FORCE:g} for every command, so demonstrations start from"
                        " the grasp a controller meets when it is evaluated or run (the Grasp skill's);"
                        " 0: the start as solved, as the shipped networks' demonstrations were recorded")


def add_encoder_error_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--encoder-error-rad", "--encoder-error", type=radians_of_error, default=0.0, metavar="RAD",
                   dest="encoder_error",
                   help="simulate joints whose links miss their encoders by up to this, drawn per joint at"
                        " each placement (backlash; default 0: exact encoders)")


def add_threads_argument(p: argparse.ArgumentParser) -> None:
    """``--threads``: one torch CPU thread by default, because two runs side by side (as
    ``scripts/battery.sh`` runs them) with two threads each contend on a 2-core machine."""
    p.add_argument("--threads", type=thread_count, default=1,
                   help="torch CPU threads (default 1, so runs in parallel do not oversubscribe the cores)")


def apply_threads(args: argparse.Namespace) -> None:
    import torch

    torch.set_num_threads(args.threads)


def trial_fields(args: argparse.Namespace) -> dict[str, Any]:
    """What the options of :func:`add_trial_options`, ``--tasks``, ``--object``, ``--seed`` and
    ``--quiet`` give the runs of ``handsdk.demonstrations.run`` (lengths in m)."""
    half_width, centre = offset_square(args)
    return {"tasks": tuple(map(task_or_number, args.tasks)), "object": args.object.name,
            "postures": tuple(args.postures), "grasp_force": args.grasp_force, "half_width": half_width,
            "centre": centre, "seed": args.seed, "encoder_error": args.encoder_error, "quiet": args.quiet,
            "sweep": sweep_options(args, args.out)}


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--ray-address``, ``--resume``: where the trials run (:mod:`handsdk.sweeps`)."""
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="run the trials as Ray tasks on a local pool of N processes (default 1: in this one)")
    p.add_argument("--ray-address", default=None, metavar="ADDRESS",
                   help="run the trials on this running Ray cluster (ray://HOST:10001, auto)")
    p.add_argument("--resume", action="store_true",
                   help="take the trials a stopped run finished from OUT/sweep.jsonl instead of running them")


def sweep_options(args: argparse.Namespace, out: Path) -> SweepOptions:
    """The sweep of :func:`add_sweep_arguments`, finished trials kept in ``out/sweep.jsonl``."""
    from handsdk.sweeps import RESUME_FILE, SweepOptions

    return validated(SweepOptions, workers=args.workers, address=args.ray_address, resume_file=out / RESUME_FILE,
                     resume=args.resume)


def add_view_arguments(p: argparse.ArgumentParser) -> None:
    """``--view`` and ``--rerun``: watch the command's rigs live (:mod:`handsdk.viz`)."""
    p.add_argument("--view", action="store_true",
                   help="show the simulation in MuJoCo's viewer (where a display exists; else it says so and"
                        " runs headless)")
    p.add_argument("--rerun", nargs="?", const="spawn", default=None, metavar="FILE.rrd",
                   help="log joints, taxels, F/T and cameras to rerun: into FILE.rrd, or (no file) to a rerun"
                        " viewer it starts")


def live_view(args: argparse.Namespace) -> LiveView:
    """The :class:`~handsdk.viz.LiveView` of :func:`add_view_arguments` (inactive without them)."""
    from handsdk.viz import LiveView

    spawn = args.rerun == "spawn"
    return LiveView(viewer=args.view, rerun_save=None if args.rerun is None or spawn else Path(args.rerun),
                    rerun_spawn=spawn)


def add_trial_options(p: argparse.ArgumentParser) -> None:
    """The options of the commands that run trials in simulation (eval, collect, rollouts): the
    offsets' square, the postures and grasp force, the encoder error, the threads, the sweep."""
    add_offset_arguments(p)
    add_postures_arguments(p)
    add_encoder_error_argument(p)
    add_threads_argument(p)
    add_sweep_arguments(p)
