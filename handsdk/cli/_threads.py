"""``--threads`` for the commands that run a network step by step in simulation (``handsdk eval``,
``collect`` and ``rollouts``). One torch CPU thread by default, because two runs side by side (as
``scripts/battery.sh`` runs them) with two threads each contend on a 2-core machine: two
``collect --demonstrator learned`` runs took about 9 s per episode each that way, against 1.3 s
with one thread each."""

from __future__ import annotations

import argparse


def _thread_count(text: str) -> int:
    try:
        count = int(text)
    except ValueError:
        count = 0
    if count < 1:
        raise argparse.ArgumentTypeError(f"needs a whole number of threads, at least 1 (got {text!r})")
    return count


def add_threads_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--threads", type=_thread_count, default=1,
                   help="torch CPU threads (default 1, so runs in parallel do not oversubscribe the cores)")


def apply_threads(args: argparse.Namespace) -> None:
    import torch

    torch.set_num_threads(args.threads)
