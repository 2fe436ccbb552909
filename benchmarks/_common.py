"""Shared helpers of the benchmark scripts."""

from __future__ import annotations

import json
from pathlib import Path


def write_json(out: dict, path) -> Path:
    """Write ``out`` as indented JSON to ``path`` (creating its folder) and say so."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")
    return path
