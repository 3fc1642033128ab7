"""``handsdk emulate digit``: a Digit's frames as an MJPEG stream on loopback (until Ctrl-C).

    handsdk emulate digit                               # MuJoCo-rendered stick, QVGA 60 fps
    handsdk emulate digit --source recording.mp4 --port 8090
    handsdk emulate digit --fault drop --every-s 2 --length 10        # 10 frames lost every 2 s

Open it with the driver as any OpenCV source (``camera: {thumb: {backend: digit, source: URL}}``).
Faults repeat every ``--every-s`` s: ``drop`` loses ``--length`` frames, ``stall`` and
``disconnect`` last ``--length`` s, ``wrong-resolution`` serves new connections frames of
another size.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

FAULTS = ("none", "drop", "stall", "disconnect", "wrong-resolution")


def register_emulate_digit(devices: Any) -> None:
    p = devices.add_parser("digit", help="a DIGIT camera as an MJPEG stream on 127.0.0.1",
                           description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--source", default="render",
                   help="render (MuJoCo, the default), synthetic (no OpenGL), or a video file")
    p.add_argument("--mode", default="QVGA_60", help="stream mode served (QVGA_60, QVGA_30, VGA_30, VGA_15)")
    p.add_argument("--port", type=int, default=0, help="TCP port (0: any free one)")
    p.add_argument("--frames", type=int, default=60, help="frames in the rendered loop")
    p.add_argument("--fault", choices=FAULTS, default="none")
    p.add_argument("--every-s", type=float, default=5.0, help="s between faults")
    p.add_argument("--length", type=float, default=1.0, help="frames (drop) or s (stall, disconnect)")
    p.add_argument("--duration-s", type=float, default=0.0, help="s to run (0 = until Ctrl-C)")
    p.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    import cv2
    import numpy as np

    from handsdk.interfaces.camera import DIGIT_SPEC
    from handsdk.sim.emulators.digit_stream import DigitStreamEmulator, make_frames

    mode = DIGIT_SPEC.mode(args.mode)
    frames = make_frames(args.source, args.frames)
    if frames[0].shape[:2] != (mode.width, mode.height):
        frames = [np.asarray(cv2.resize(f, (mode.height, mode.width)), dtype=np.uint8) for f in frames]
    emulator = DigitStreamEmulator(frames, mode, port=args.port)
    emulator.faults.wrong_resolution = args.fault == "wrong-resolution"
    emulator.start()
    print(f"emulating a DIGIT ({mode.name}) at {emulator.url}; Ctrl-C stops", flush=True)
    start = next_fault = time.monotonic()
    try:
        while args.duration_s <= 0 or time.monotonic() - start < args.duration_s:
            now = time.monotonic()
            if args.fault in ("drop", "stall", "disconnect") and now >= next_fault + args.every_s:
                next_fault = now
                _inject(emulator, args.fault, args.length)
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        emulator.close()
    print(f"{emulator.frames_sent} frames sent")
    return 0


def _inject(emulator: Any, fault: str, length: float) -> None:
    if fault == "drop":
        emulator.faults.drop(int(length))
    elif fault == "disconnect":
        emulator.faults.disconnect(refuse_for=length)
    else:
        emulator.faults.stall = True
        time.sleep(length)
        emulator.faults.stall = False
