"""Strict-JSON copies of results: the project's one NaN cleaner.

``json.dumps`` writes NaN and Infinity, which are not JSON; every report, result and message of the
project goes through :func:`json_safe` first.  No project imports: any layer may use it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["json_safe"]


def json_safe(o):
    """Plain-Python copy of ``o``: dict keys as strings, tuples and arrays as lists, numpy scalars as
    Python ones, NaN and infinities as None, paths as strings, objects with ``as_dict()`` by that."""
    if isinstance(o, dict):
        return {str(k): json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in o]
    if isinstance(o, (bool, np.bool_)):
        return bool(o)
    if isinstance(o, (int, np.integer)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "as_dict"):
        return json_safe(o.as_dict())
    return o
