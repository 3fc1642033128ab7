"""Progress lines off a terminal, a bar on one, nothing when quiet."""

from __future__ import annotations

import io

from tqdm import tqdm

from handsdk.progress import progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_lines_come_at_most_every_interval_and_always_at_the_end() -> None:
    out = io.StringIO()
    bar = progress(100, "handsdk eval", "episodes", stream=out, interval_s=3600)
    for _ in range(99):
        bar.update()
    assert out.getvalue() == ""  # within the interval: no line yet
    bar.update()
    assert out.getvalue().startswith("handsdk eval: 100/100 episodes, ")
    bar.close()
    assert len(out.getvalue().splitlines()) == 1  # close repeats nothing already shown


def test_close_shows_where_unfinished_work_stopped() -> None:
    out = io.StringIO()
    bar = progress(10, "train", "epochs", stream=out, interval_s=3600)
    bar.update(3)
    bar.set_postfix(val="0.5")
    bar.close()
    assert out.getvalue().startswith("train: 3/10 epochs, val 0.5, ")


def test_quiet_shows_nothing_and_a_terminal_gets_a_bar() -> None:
    out = io.StringIO()
    quiet = progress(5, "x", "steps", quiet=True, stream=out, interval_s=0)
    quiet.update(5)
    quiet.close()
    assert out.getvalue() == ""
    assert isinstance(progress(5, "x", "steps", stream=Terminal()), tqdm)
