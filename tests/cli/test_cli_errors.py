"""The handsdk command turns a handsdk error its handler does not handle into one line and exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from handsdk.cli import main
from handsdk.interfaces.errors import ConfigurationError


def test_an_sdk_error_ends_the_command_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "no_such_controller"
    assert main(["train", "--synthetic", "--init", str(missing), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("handsdk train: no controller at") and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_verbose_shows_the_error_itself(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match="no controller at"):
        main(["-v", "train", "--synthetic", "--init", str(tmp_path / "missing"), "--out", str(tmp_path / "out")])
