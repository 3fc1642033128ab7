"""The examples run as a user would run them."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_correction_map_example_corrects_the_push_interpolation_misses() -> None:
    result = subprocess.run([sys.executable, str(EXAMPLES / "correction_map_push.py"), "-5", "0"],
                            capture_output=True, text=True, timeout=300, check=True)
    lines = result.stdout.splitlines()
    assert lines[0].startswith("interpolation") and "contacts judge: contacts off" in lines[0]
    assert lines[1].startswith("correction map") and "contacts judge: success;" in lines[1]
    located = re.search(r"located the object at x (\S+) mm, y (\S+) mm", lines[2])
    assert located is not None, lines[2]
    # the estimator reads the start grasp's sensors: within 1.5 mm of where the stage put it
    assert abs(float(located[1]) + 5.0) < 1.5 and abs(float(located[2])) < 1.5


def test_the_interpolation_example_grasps_and_twists_step_by_step() -> None:
    result = subprocess.run([sys.executable, str(EXAMPLES / "interpolation_twist.py")],
                            capture_output=True, text=True, timeout=300, check=True)
    lines = result.stdout.splitlines()
    assert lines[-1] == "outcome: success (skill: goal reached)"
    progress = [float(re.search(r"progress +(\d+)%", line)[1]) for line in lines[:-1]]  # type: ignore[index]
    assert progress == sorted(progress) and progress[-1] == 100


def test_no_example_imports_the_evaluation() -> None:
    """Application code grasps and runs skills through the SDK's public packages."""
    for path in EXAMPLES.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [node.module or ""] if isinstance(node, ast.ImportFrom) else \
                [a.name for a in node.names] if isinstance(node, ast.Import) else []
            assert not [n for n in names if n.startswith("handsdk.evaluation")], path.name
