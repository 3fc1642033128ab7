"""A robot PC installs ``handsdk`` without its extras: the drivers and the device commands run
with torch, gymnasium, rerun and ray missing, and a feature that needs one says which extra
installs it (``pip install 'handsdk[learn]'``).

Each check runs in a fresh interpreter whose imports of those packages fail, as they would
where they are not installed (a ``sys.meta_path`` finder refuses them).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

from handsdk.extras import EXTRAS

ROOT = Path(__file__).resolve().parents[1]

BLOCK = textwrap.dedent(f"""
    import importlib.abc, sys

    class Missing(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.partition(".")[0] in {sorted(EXTRAS)!r}:
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
            return None

    sys.meta_path.insert(0, Missing())
    """)


def run_without_extras(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    script = tmp_path / "without_extras.py"
    script.write_text(BLOCK + textwrap.dedent(code))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)


def test_the_blocker_does_block(tmp_path: Path) -> None:
    result = run_without_extras("import torch\n", tmp_path)
    assert result.returncode != 0 and "No module named 'torch'" in result.stderr


def test_drivers_and_cli_import_without_extras(tmp_path: Path) -> None:
    result = run_without_extras("""
        import pkgutil
        import handsdk.drivers

        names = [m.name for m in pkgutil.walk_packages(handsdk.drivers.__path__, "handsdk.drivers.")]
        for name in names:
            __import__(name)
        import handsdk.cli
        import handsdk.controllers
        assert not any(m.partition(".")[0] in ("torch", "gymnasium", "rerun", "ray") for m in sys.modules)
        print(len(names), "driver modules")
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout.split()[0]) >= 5


@pytest.mark.parametrize("argv", [["--help"], ["devices", "--help"], ["check", "--help"], ["emulate", "--help"],
                                  ["record", "--help"]])
def test_device_commands_help_without_extras(argv: list[str], tmp_path: Path) -> None:
    result = run_without_extras(f"""
        from handsdk.cli import main
        try:
            main({argv!r})
        except SystemExit as stop:
            sys.exit(stop.code)
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "usage: handsdk" in result.stdout


def test_devices_and_record_run_without_extras(tmp_path: Path) -> None:
    """``handsdk devices`` lists what it finds, and ``record`` records the seeds' MuJoCo rig under
    a controller that learns nothing, all without torch."""
    result = run_without_extras(f"""
        from handsdk.cli import main
        assert main(["devices"]) == 0
        assert main(["record", "--rig", "seed", "--controller", "hold", "--episodes", "1", "--steps", "3",
                     "--out", {str(tmp_path / "rec")!r}]) == 0
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert list((tmp_path / "rec").glob("episode_*.h5"))


@pytest.mark.parametrize(("module", "extra"), [
    ("handsdk.models", "learn"), ("handsdk.models.card", "learn"), ("handsdk.skills.learned", "learn"),
    ("handsdk.training.run", "learn"), ("handsdk.data.datasets", "learn"), ("handsdk.gym", "gym")])
def test_optional_features_name_their_extra(module: str, extra: str, tmp_path: Path) -> None:
    result = run_without_extras(f"""
        import importlib
        from handsdk.interfaces.errors import ConfigurationError
        try:
            importlib.import_module({module!r})
        except ConfigurationError as err:
            print(err)
        else:
            sys.exit("imported without its extra")
        """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"pip install 'handsdk[{extra}]'" in result.stdout


def test_a_learned_controller_on_the_command_line_names_its_extra(tmp_path: Path) -> None:
    result = run_without_extras("""
        from handsdk.cli import main
        sys.exit(main(["record", "--rig", "seed", "--controller", "pretrained:twist", "--episodes", "1",
                       "--steps", "1", "--out", "rec"]))
        """, tmp_path)
    assert result.returncode == 2, result.stderr
    assert "pip install 'handsdk[learn]'" in result.stderr
    assert "Traceback" not in result.stderr


def test_core_dependencies_leave_the_extras_out() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = {dep.split(">")[0].split("=")[0].split("[")[0].strip() for dep in project["dependencies"]}
    extras = project["optional-dependencies"]
    for distribution, extra in EXTRAS.values():
        assert distribution not in core
        assert any(dep.startswith(distribution) for dep in extras[extra])
    assert extras["all"] == [f"handsdk[{','.join(sorted({extra for _, extra in EXTRAS.values()}))}]"]
