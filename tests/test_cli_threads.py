"""``--threads`` of the commands that step a network in simulation: one torch thread unless asked."""

import pytest
import torch

from handsdk.cli import build_parser
from handsdk.cli._threads import apply_threads

REQUIRED = {
    "eval": [],
    "collect": ["--out", "x"],
    "rollouts": ["--learner", "pretrained:twist_push", "--out", "x"],
}


@pytest.mark.parametrize("command", sorted(REQUIRED))
def test_one_thread_by_default_and_as_asked(command: str) -> None:
    parser = build_parser()
    assert parser.parse_args([command, *REQUIRED[command]]).threads == 1
    assert parser.parse_args([command, *REQUIRED[command], "--threads", "3"]).threads == 3


def test_apply_threads_sets_torch_and_keeps_at_least_one() -> None:
    before = torch.get_num_threads()
    parser = build_parser()
    try:
        apply_threads(parser.parse_args(["collect", "--out", "x", "--threads", "2"]))
        assert torch.get_num_threads() == 2
        apply_threads(parser.parse_args(["collect", "--out", "x", "--threads", "0"]))
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)
