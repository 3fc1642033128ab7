"""examples/digit_perception.py runs as a user would run it."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "digit_perception.py"


def test_the_perception_example_reads_a_stick_pressed_harder_and_harder() -> None:
    result = subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True, timeout=300,
                            check=True)
    lines = result.stdout.splitlines()
    assert "QVGA_30, vendor orientation" in lines[0]
    frames = [line for line in lines if line.startswith("frame")]
    assert len(frames) == 31 and "no contact" in frames[0]
    strengths = [float(re.search(r" s +([\d.]+)", line)[1]) for line in frames]  # type: ignore[index]
    assert strengths[1:] == sorted(strengths[1:])  # pressed harder every frame
    assert "grasp" in frames[-1] and "grasp" not in frames[0]
