"""Session-wide test settings.

MuJoCo picks its OpenGL backend when it is first imported: the tests render offscreen (the
filmstrips, the Digit gel), so choose EGL before anything imports mujoco, as ``make test`` and
``handsdk demo`` do; a caller's own ``MUJOCO_GL`` wins.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
