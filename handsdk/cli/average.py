"""``handsdk average``: average the weights of controllers fine-tuned from one network
(:mod:`handsdk.models.averaging`), e.g. a DAgger round that gained one task and lost another,
blended with the round before it; or, with ``--outputs``, keep both networks and average their
predictions at every step (an output ensemble)::

    handsdk average pretrained:twist_push experiments/twist_push/round30 --weights 0.5 0.5 --out soup/r20_r30
    handsdk average experiments/twist_push/round20 soup/r20_r30 --outputs --out ensemble/r20_soup
    handsdk average experiments/twist_push/round20 pretrained:twist_push --outputs --weights 0 1 \
        --push-weights 0.5 0.5 --out ensemble/push_borrows   # the mix follows the task parameter

Writes ``<out>.safetensors`` and ``<out>.json``, for ``handsdk eval --controller <out>``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("average", help="average the weights (a model soup) or the predictions (--outputs) of fine-tunes of one controller")
    p.add_argument("controllers", nargs="+", metavar="CONTROLLER",
                   help="two or more saved stems or pretrained:NAME, fine-tuned from one network")
    p.add_argument("--weights", type=float, nargs="+", default=None,
                   help="one per controller, scaled to sum to 1 (default: equal)")
    p.add_argument("--keep", action="append", default=[], metavar="PREFIX",
                   help="take the tensors whose names start with PREFIX (e.g. encoder.) unchanged"
                        " from the first controller (repeatable)")
    p.add_argument("--outputs", action="store_true",
                   help="keep every network whole and average their predictions at each step (an"
                        " ensemble: one forward pass per network) instead of their weights")
    p.add_argument("--push-weights", type=float, nargs="+", default=None, metavar="W",
                   help="with --outputs: the mix at task parameter +1 (push), --weights then holding at"
                        " -1 (twist) and the two mixed linearly between")
    p.add_argument("--dtype", default="float16", choices=["float32", "float16"], help="saved weights")
    p.add_argument("--out", type=Path, required=True, metavar="STEM", help="where to write the average")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.models.averaging import average_controllers, ensemble_controllers
    from handsdk.models.card import save_controller

    try:
        if args.outputs and args.keep:
            raise ConfigurationError("--keep applies to a weight average; an ensemble (--outputs) keeps every"
                                     " network whole")
        if args.push_weights is not None and not args.outputs:
            raise ConfigurationError("--push-weights mixes an ensemble's predictions: add --outputs")
        if args.outputs:
            model, card = ensemble_controllers(args.controllers, args.weights, args.push_weights)
        else:
            model, card = average_controllers(args.controllers, args.weights, args.keep)
        weights, _ = save_controller(args.out, model, card, dtype=args.dtype)
    except (ConfigurationError, OSError) as err:
        print(f"handsdk average: {err}", file=sys.stderr)
        return 2
    kind = "ensemble" if args.outputs else "average"
    mix = ", ".join(f"{a['weight']:.3g} x {a['controller']}" for a in card.training[kind])
    if card.ensemble_push:
        push = ", ".join(f"{a['weight']:.3g} x {a['controller']}" for a in card.training["ensemble_push"])
        mix = f"at twist {mix}; at push {push}"
    print(f"wrote {weights} ({card.architecture} {kind}): {mix}")
    return 0
