"""``--threads`` of the commands that step a network in simulation: one torch thread unless asked."""

import pytest
import torch

from handsdk.cli import build_parser
from handsdk.cli._options import apply_threads

REQUIRED = {
    "eval": [],
    "collect": ["--out", "x"],
    "rollouts": ["--controller", "pretrained:twist_push", "--out", "x"],
}


@pytest.mark.parametrize("command", sorted(REQUIRED))
def test_one_thread_by_default_and_as_asked(command: str) -> None:
    parser = build_parser()
    assert parser.parse_args([command, *REQUIRED[command]]).threads == 1
    assert parser.parse_args([command, *REQUIRED[command], "--threads", "3"]).threads == 3


@pytest.mark.parametrize("bad", ["0", "-2", "two"])
def test_a_count_below_one_or_not_a_number_is_a_usage_error(bad: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["collect", "--out", "x", "--threads", bad])
    assert exit_.value.code == 2
    assert "at least 1" in capsys.readouterr().err


def test_apply_threads_sets_torch() -> None:
    before = torch.get_num_threads()
    try:
        apply_threads(build_parser().parse_args(["collect", "--out", "x", "--threads", "2"]))
        assert torch.get_num_threads() == 2
        apply_threads(build_parser().parse_args(["collect", "--out", "x"]))
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)
