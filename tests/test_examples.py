"""The examples run as a user would run them."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_correction_map_example_corrects_the_push_interpolation_misses() -> None:
    result = subprocess.run([sys.executable, str(EXAMPLES / "correction_map_push.py"), "-5", "0"],
                            capture_output=True, text=True, timeout=300, check=True)
    lines = result.stdout.splitlines()
    assert lines[0].startswith("interpolation") and "contacts off" in lines[0]
    assert lines[1].split()[-1] == "success"
    located = re.search(r"located the object at x (\S+) mm, y (\S+) mm", lines[2])
    assert located is not None, lines[2]
    # the estimator reads the start grasp's sensors: within 1.5 mm of where the stage put it
    assert abs(float(located[1]) + 5.0) < 1.5 and abs(float(located[2])) < 1.5
