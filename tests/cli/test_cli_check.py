"""``handsdk check ROLE.BACKEND`` builds any registered backend through the registry, one that
joins through the ``handsdk.backends`` entry points included, from its rig-file section unchanged."""

from __future__ import annotations

import json
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

from handsdk import backends
from handsdk.cli import main

PLUGIN = '''
from typing import Any, Literal

from handsdk.config import DeviceConfig
from handsdk.testing.fakes import FakeHand

BUILT: list[Any] = []


class FakeCheckHandConfig(DeviceConfig):
    backend: Literal["fake_check"] = "fake_check"
    port: str = "/dev/null"
    gain: float = 1.0


class FakeCheckHand(FakeHand):
    backend = "fake_check"
    Config = FakeCheckHandConfig

    @classmethod
    def from_config(cls, name: str, config: FakeCheckHandConfig, resources: Any) -> "FakeCheckHand":
        BUILT.append(config)
        return cls(name)
'''


@pytest.fixture
def plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """A distribution installed on sys.path whose entry point registers ``hand.fake_check``."""
    (tmp_path / "handsdk_fake_check.py").write_text(PLUGIN)
    info = tmp_path / "handsdk_fake_check-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: handsdk-fake-check\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent("""\
        [handsdk.backends]
        hand.fake_check = handsdk_fake_check:FakeCheckHand
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    backends._entry_point_table.cache_clear()
    import handsdk_fake_check

    yield handsdk_fake_check
    backends._entry_point_table.cache_clear()
    sys.modules.pop("handsdk_fake_check", None)


def test_a_backend_from_an_entry_point_is_checked(plugin: ModuleType, capsys: pytest.CaptureFixture[str]) -> None:
    assert "hand.fake_check" in backends.registered() and "hand.fake_check" not in backends.BUILTIN
    assert main(["check", "hand.fake_check", "port=/dev/ttyX", "gain=2.5", "--allow-motion"]) == 0
    out = capsys.readouterr().out
    assert "checking hand.fake_check 'hand' (moves ALLOWED)" in out and "PASS  small_move" in out
    assert (plugin.BUILT[-1].port, plugin.BUILT[-1].gain) == ("/dev/ttyX", 2.5)


def test_the_rig_files_section_reaches_the_backend_unchanged(plugin: ModuleType, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"name": "bench", "hand": {"backend": "fake_check", "port": "/dev/ttyY", "gain": 3}}))
    assert main(["check", "hand.fake_check", "--rig", str(rig)]) == 0
    assert plugin.BUILT[-1].model_dump() == {"backend": "fake_check", "port": "/dev/ttyY", "gain": 3.0}
    assert main(["check", "hand.fake_check", "gain=4", "--rig", str(rig)]) == 0  # a setting over the file's
    assert plugin.BUILT[-1].gain == 4.0 and plugin.BUILT[-1].port == "/dev/ttyY"
    capsys.readouterr()
    assert main(["check", "hand.mujoco", "--rig", str(rig)]) == 2  # the rig's hand is on another backend
    assert "has no hand device on backend 'mujoco'" in capsys.readouterr().err


def test_bad_targets_and_settings_are_one_line_errors(plugin: ModuleType, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "hand.nonsense"]) == 2
    err = capsys.readouterr().err
    assert "no hand backend named 'nonsense'" in err and "fake_check" in err and "Traceback" not in err
    assert main(["check", "gripper.fake_check"]) == 2
    assert "expected ROLE.BACKEND" in capsys.readouterr().err
    assert main(["check", "hand.fake_check", "speed=3"]) == 2
    err = capsys.readouterr().err
    assert "hand.speed: Extra inputs are not permitted" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as exit_:
        main(["check", "hand.fake_check", "port"])
    assert exit_.value.code == 2 and "expected KEY=VALUE" in capsys.readouterr().err



@pytest.mark.parametrize("argv", [["hand.mujoco", "--allow-motion"], ["tactile.mujoco", "fingertip=index"],
                                  ["force_torque.mujoco", "fingertip=thumb"], ["stage.mujoco", "--allow-motion"]])
def test_the_simulated_backends_pass_through_the_same_command(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # time passes on the simulated world's clock: each check's advance steps its physics
    assert main(["check", *argv]) == 0
    assert "FAIL" not in capsys.readouterr().out
