"""Which numbers of a JSON document changed, compared as float64 bytes (the
editor's "untouched values come back bit for bit")."""

from __future__ import annotations

import json
import struct


def numbers(obj, path=()):
    """Every number of a parsed JSON document with its path of keys and indices."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from numbers(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from numbers(v, path + (i,))
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path, obj


def changed_numbers(before: bytes, after: bytes) -> set:
    """The paths of the numbers whose float64 bytes differ between two JSON
    documents of the same structure (an AssertionError if the structure differs)."""
    a, b = dict(numbers(json.loads(before))), dict(numbers(json.loads(after)))
    assert a.keys() == b.keys(), "the documents' structures differ"
    return {p for p in a if struct.pack("<d", float(a[p])) != struct.pack("<d", float(b[p]))}
