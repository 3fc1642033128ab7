"""One object syntax everywhere: ``sphere_40`` or ``cylinder:35`` (shape and size in mm), parsed
by one function for every command that takes an object."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.cli import build_parser, main
from handsdk.cli._options import object_spec, objects_of
from handsdk.interfaces.errors import ConfigurationError

SHAPES = ("sphere", "cylinder", "egg", "cube")
ObjectSpec = type(object_spec("sphere_40"))  # the one parser, wherever it lives

# every command that takes an object, with the options it needs besides
COMMANDS = {
    "record": ["--out", "x"],
    "replay": ["episode.h5"],
    "eval": [],
    "collect": ["--out", "x"],
    "rollouts": ["--out", "x", "--controller", "pretrained:twist_push"],
    "ceiling": ["--data", "x"],
    "postures": [],
}


@given(shape=st.sampled_from(SHAPES), mm=st.integers(20, 60))
def test_a_name_and_shape_with_size_in_mm_are_the_same_object(shape: str, mm: int) -> None:
    by_name, by_size = ObjectSpec.parse(f"{shape}_{mm}"), ObjectSpec.parse(f"{shape}:{mm}")
    assert by_name == by_size
    assert (by_name.shape, by_name.name) == (shape, f"{shape}_{mm}")
    assert by_name.size == pytest.approx(mm / 1000)
    assert ObjectSpec.parse(f" {shape.upper()}_{mm} ") == by_name


@given(shape=st.sampled_from(SHAPES), mm=st.floats(20, 60, allow_nan=False).map(lambda v: round(v, 2)))
def test_fractional_millimetres_parse(shape: str, mm: float) -> None:
    assert ObjectSpec.parse(f"{shape}:{mm}").size == pytest.approx(mm / 1000)


@given(text=st.text(max_size=20))
def test_any_text_is_an_object_or_a_configuration_error(text: str) -> None:
    try:
        spec = ObjectSpec.parse(text)
    except ConfigurationError as err:
        assert str(err).startswith(f"object {text!r}: ") and "\n" not in str(err)
    else:
        assert spec.shape in SHAPES and 0.020 <= spec.size <= 0.060


@given(shape=st.sampled_from(SHAPES), mm=st.one_of(st.integers(0, 19), st.integers(61, 10_000)))
def test_sizes_outside_the_range_are_refused_in_mm(shape: str, mm: int) -> None:
    with pytest.raises(ConfigurationError, match=f"{mm} mm is outside 20-60 mm"):
        ObjectSpec.parse(f"{shape}_{mm}")


def test_an_unknown_shape_names_the_known_ones() -> None:
    with pytest.raises(ConfigurationError, match="no shape 'blob'; known: sphere, cylinder, egg, cube"):
        ObjectSpec.parse("blob_40")
    with pytest.raises(argparse.ArgumentTypeError, match="expected <shape>_<mm> or <shape>:<mm>"):
        object_spec('{"shape": "sphere"}')


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_takes_the_same_object_syntax(command: str) -> None:
    args = build_parser().parse_args([command, *COMMANDS[command], "--object", "cylinder:35"])
    parsed = objects_of(args) if command == "eval" else [args.object]
    assert parsed == [ObjectSpec("cylinder", 0.035)]


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_bad_object_is_one_line_and_exit_2(command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([command, *COMMANDS[command], "--object", "blob_3"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    flag = "--object/--objects" if command == "eval" else "--object"
    assert err == (f"handsdk {command}: error: argument {flag}: object 'blob_3': no shape 'blob'; known: sphere,"
                   f" cylinder, egg, cube (handsdk {command} -h shows the usage)")


def test_eval_takes_several_objects_and_the_old_flag() -> None:
    args = build_parser().parse_args(["eval", "--objects", "sphere_40", "egg:40"])
    assert [o.name for o in objects_of(args)] == ["sphere_40", "egg_40"]
    assert [o.name for o in objects_of(build_parser().parse_args(["eval"]))] == ["sphere_40"]
