"""Path files: JSON ``{"waypoints": [[x, y, h], ...]}``, start and goal included.

x and y are in the scenario's planning frame, h is height above terrain. `plan` writes this
format and `evaluate`/`check` read it, so a planned path can be re-scored or edited by hand.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fsutil import atomic_write_text
from ..values import waypoint_rows


def load_path(path: str | Path) -> np.ndarray:
    """Waypoints as an (N, 3) array; any malformed content is an InputError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "no such path file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"not valid JSON: {exc}") from None
    except ValueError:  # Python's int() refuses a 4,300-digit literal: no path has such a number
        raise InputError(path, None, "not valid JSON: an integer of more than 4300 digits") from None
    if not isinstance(data, dict) or "waypoints" not in data:
        raise InputError(path, "waypoints", "missing required key")
    return np.array(waypoint_rows(data["waypoints"], path, "waypoints"), dtype=float)  # the API's arrays' rule too


def save_path(path: str | Path, W: np.ndarray, **extra) -> None:
    """Write waypoints (and any extra JSON-able metadata) atomically."""
    body = {"waypoints": [[round(float(v), 6) for v in p] for p in np.asarray(W)], **extra}
    atomic_write_text(path, json.dumps(body, indent=1) + "\n")
