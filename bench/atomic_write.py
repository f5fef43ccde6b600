"""Whole-file output for the bench scripts: a reader never sees a half-written table."""
import os
from pathlib import Path


def write_atomic(path, text):
    """Writes text to path through a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
