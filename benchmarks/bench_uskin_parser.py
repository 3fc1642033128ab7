"""uSkin serial parser throughput, as a ratio to the data rate of 4 fingertip boards at 1 kHz.

The stream: 4 boards' worth of 24-taxel frames (153 bytes each), interleaved, fed in 4096-byte
chunks (a USB-serial read of a backlog), and fed one frame per call (what the live reader gets
from a port that delivers frames as they come), on one core. Baseline: the data rate the parser
must keep up with, 4 boards x 1000 frames/s = 4000 frames/s. Frames decode their counts when
read (the driver reads the newest frame per sensor, at the control rate); one line also decodes
every frame, the cost if a consumer read them all. Also: the same stream with 1 % of the frames
corrupted and random bytes between frames, and 1e6 random bytes (no frame may come out).

    .venv/bin/python benchmarks/bench_uskin_parser.py [--frames 40000] [--chunk 4096] [--repeat 7]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from handsdk.drivers.uskin_serial.protocol import UskinParser, encode_frame

BOARDS = 4
RATE_HZ = 1000.0
NEEDED_FPS = BOARDS * RATE_HZ


def make_stream(n_frames: int, corrupt: float, seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed)
    parts = []
    for index in range(n_frames):
        frame = bytearray(encode_frame(index % BOARDS, 0, index // BOARDS, rng.integers(0, 65536, (24, 3))))
        if corrupt and rng.random() < corrupt:
            frame[10] ^= 0xFF
            parts.append(rng.bytes(int(rng.integers(1, 40))))
        parts.append(bytes(frame))
    return b"".join(parts)


def chunks(data: bytes, size: int) -> list[bytes]:
    return [data[offset : offset + size] for offset in range(0, len(data), size)]


def throughput(pieces: list[bytes], repeat: int, decode: bool = False) -> tuple[float, int, UskinParser]:
    """Best of ``repeat`` runs of feeding ``pieces`` in turn: accepted frames per CPU second
    (``decode``: each frame's counts decoded too)."""
    best = 0.0
    frames = 0
    parser = UskinParser()
    for _ in range(repeat):
        parser = UskinParser()
        start = time.process_time()
        frames = 0
        for piece in pieces:
            accepted = parser.feed(piece)
            if decode:
                for frame in accepted:
                    _ = frame.counts
            frames += len(accepted)
        elapsed = time.process_time() - start
        best = max(best, frames / elapsed)
    return best, frames, parser


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40000)
    parser.add_argument("--chunk", type=int, default=4096)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()

    clean = make_stream(args.frames, 0.0)
    fps, n, _ = throughput(chunks(clean, args.chunk), args.repeat)
    print(f"uskin parser (clean) vs 4 boards x 1 kHz: {fps / 1e3:.1f}k vs {NEEDED_FPS / 1e3:.1f}k frames/s, "
          f"ratio {fps / NEEDED_FPS:.0f} (N={n}, chunk {args.chunk} B)")
    fps, n, _ = throughput(chunks(clean, 153), args.repeat)
    decoded, _, _ = throughput(chunks(clean, 153), args.repeat, decode=True)
    print(f"uskin parser (clean, frame by frame as the live reader feeds it) vs 4 boards x 1 kHz: "
          f"{fps / 1e3:.1f}k vs {NEEDED_FPS / 1e3:.1f}k frames/s, ratio {fps / NEEDED_FPS:.0f} (N={n}); "
          f"decoding every frame's counts too: ratio {decoded / NEEDED_FPS:.0f}")

    dirty = make_stream(args.frames, 0.01, seed=1)
    fps, n, p = throughput(chunks(dirty, args.chunk), args.repeat)
    print(f"uskin parser (1% corrupted + noise) vs 4 boards x 1 kHz: {fps / 1e3:.1f}k vs "
          f"{NEEDED_FPS / 1e3:.1f}k frames/s, ratio {fps / NEEDED_FPS:.0f} (N={n}, rejected {p.stats.rejected}, "
          f"gaps {p.stats.gaps})")

    noise = np.random.default_rng(2).bytes(1_000_000)
    p = UskinParser()
    start = time.process_time()
    accepted = sum(len(p.feed(noise[o : o + args.chunk])) for o in range(0, len(noise), args.chunk))
    elapsed = time.process_time() - start
    print(f"uskin parser on 1e6 random bytes: {accepted} frames accepted, {p.stats.rejected} candidate "
          f"frames rejected, {len(noise) / elapsed / 1e6:.1f} MB/s")


if __name__ == "__main__":
    main()
