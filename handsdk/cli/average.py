"""``handsdk average``: average the weights of controllers fine-tuned from one network
(:mod:`handsdk.models.averaging`), e.g. a DAgger round that gained one task and lost another,
blended with the round before it::

    handsdk average pretrained:twist_push experiments/twist_push/round30 --weights 0.5 0.5 --out soup/r20_r30

Writes ``<out>.safetensors`` and ``<out>.json``, for ``handsdk eval --controller <out>``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("average", help="average the weights of fine-tunes of one controller (a model soup)")
    p.add_argument("controllers", nargs="+", metavar="CONTROLLER",
                   help="two or more saved stems or pretrained:NAME, fine-tuned from one network")
    p.add_argument("--weights", type=float, nargs="+", default=None,
                   help="one per controller, scaled to sum to 1 (default: equal)")
    p.add_argument("--keep", action="append", default=[], metavar="PREFIX",
                   help="take the tensors whose names start with PREFIX (e.g. encoder.) unchanged"
                        " from the first controller (repeatable)")
    p.add_argument("--dtype", default="float16", choices=["float32", "float16"], help="saved weights")
    p.add_argument("--out", type=Path, required=True, metavar="STEM", help="where to write the average")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.models.averaging import average_controllers
    from handsdk.models.card import save_controller

    try:
        model, card = average_controllers(args.controllers, args.weights, args.keep)
        weights, _ = save_controller(args.out, model, card, dtype=args.dtype)
    except (ConfigurationError, OSError) as err:
        print(f"handsdk average: {err}", file=sys.stderr)
        return 2
    mix = ", ".join(f"{a['weight']:.3g} x {a['controller']}" for a in card.training["average"])
    print(f"wrote {weights} ({card.architecture}): {mix}")
    return 0
