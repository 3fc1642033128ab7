"""Saved controllers and correction maps are file pairs sharing a stem: ``<stem>.safetensors``
(the arrays) and ``<stem>.json`` (the card). A stem may hold dots of its own (``soup_0.5``), so
only these two suffixes are ever taken off or put on; ``Path.with_suffix`` would turn
``soup_0.5`` into ``soup_0.safetensors``.

>>> weights_file("out/soup_0.5"), card_file("out/soup_0.5.safetensors")
(PosixPath('out/soup_0.5.safetensors'), PosixPath('out/soup_0.5.json'))
"""

from __future__ import annotations

from pathlib import Path

SUFFIXES = (".safetensors", ".json")


def stem_of(path: str | Path) -> Path:
    """``path`` without a ``.safetensors`` or ``.json`` suffix (any other suffix is the stem's)."""
    path = Path(path)
    return path.with_suffix("") if path.suffix in SUFFIXES else path


def weights_file(path: str | Path) -> Path:
    """The ``.safetensors`` file of the stem ``path`` names (or of either of its files)."""
    stem = stem_of(path)
    return stem.with_name(stem.name + ".safetensors")


def card_file(path: str | Path) -> Path:
    """The ``.json`` card of the stem ``path`` names (or of either of its files)."""
    stem = stem_of(path)
    return stem.with_name(stem.name + ".json")
