"""One promise shared by every conformance kit: a sample never changes once it is returned.

A skill may keep the observation it acted on (a filmstrip, a recorder, an LSTM's input window);
if a backend handed out its cached object, or stamped ``age`` into it on the next read, what the
skill kept would change under it. :func:`sample_mutation` reads a sample, lets time pass and reads
again, and says what, if anything, changed in the first one.

Imports only the standard library and numpy.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np


def _fingerprint(sample: Any) -> dict[str, Any]:
    """Every field of a dataclass sample, arrays copied (the comparison must not alias them)."""
    return {f.name: (np.array(v, copy=True) if isinstance(v := getattr(sample, f.name), np.ndarray) else v)
            for f in dataclasses.fields(sample)}


def _writeable_arrays(sample: Any) -> list[str]:
    return [f.name for f in dataclasses.fields(sample)
            if isinstance(v := getattr(sample, f.name), np.ndarray) and v.flags.writeable]


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape \
            and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    return bool(a == b)


def sample_mutation(read: Callable[[], Any], advance: Callable[[], None], reads: int = 3) -> str | None:
    """None if a sample from ``read`` stays as it was over ``reads`` further reads with time
    passing between them, else a sentence saying what changed (or which arrays are writeable)."""
    first = read()
    if not dataclasses.is_dataclass(first):
        return f"read() returned a {type(first).__name__}, not a frozen dataclass sample"
    writeable = _writeable_arrays(first)
    if writeable:
        return f"the sample's arrays {writeable} are writeable; a returned sample must be read-only"
    before = _fingerprint(first)
    for _ in range(reads):
        advance()
        later = read()
        if later is first:
            return "read() returned the same object twice; each read must return a sample of its own"
    changed = [name for name, value in before.items() if not _same(value, getattr(first, name))]
    if changed:
        return f"fields {changed} of a returned sample changed after later reads"
    return None
