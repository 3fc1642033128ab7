"""``handsdk --help`` shows the SDK's commands apart from the research ones; ``--version`` says the
installed package's version; bad options are one line."""

from __future__ import annotations

from importlib.metadata import version

import pytest

from handsdk.cli import SDK_COMMANDS, build_parser, main


def _help(capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


def test_version_is_the_package_metadatas(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"handsdk {version('handsdk')}"


def test_help_groups_the_sdk_commands_apart_from_the_research_ones(capsys: pytest.CaptureFixture[str]) -> None:
    text = _help(capsys)
    sdk, research = text.split("SDK commands")[1].split("research commands")
    listed = {line.split()[0] for line in sdk.splitlines()[1:] if line.startswith("  ")}
    assert listed == {"devices", "check", "emulate", "record", "replay", "view", "dataset", "demo", "eval"} == set(SDK_COMMANDS)
    others = {line.split()[0] for line in research.splitlines()[1:] if line.startswith("  ")}
    assert {"collect", "train", "rollouts", "average", "ceiling", "postures", "relabel"} <= others
    registered = set(build_parser()._subparsers._group_actions[0].choices)  # type: ignore[union-attr]
    assert listed | others == registered and not listed & others  # every command in one group
    sdk_lines = [line.split()[0] for line in sdk.splitlines()[1:] if line.startswith("  ")]
    assert sdk_lines == list(SDK_COMMANDS)  # in the SDK's order: devices first, eval last


def test_a_missing_command_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == "handsdk: error: the following arguments are required: COMMAND (handsdk -h shows the usage)"


def test_a_bad_value_is_one_line_naming_the_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["eval", "--trials", "many"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handsdk eval: error: argument --trials: invalid int value: 'many'")
    assert len(err.splitlines()) == 1
