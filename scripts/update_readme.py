#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Regenerates the README's result blocks: everything between `<!-- BEGIN path -->` and
`<!-- END path -->` is replaced by the file at `path` (relative to the repository root), written
by the main job. A block whose file is missing is left as it is."""
import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
readme = root / "README.md"
text = readme.read_text()
pattern = re.compile(r"(<!-- BEGIN (\S+) -->\n)(.*?)(<!-- END \2 -->)", re.S)


def fill(m):
    src = root / m.group(2)
    if not src.exists():
        print(f"update_readme: {m.group(2)} missing, block kept", file=sys.stderr)
        return m.group(0)
    return m.group(1) + src.read_text().rstrip() + "\n" + m.group(4)


new = pattern.sub(fill, text)
if new != text:
    tmp = readme.with_suffix(".md.tmp")
    tmp.write_text(new)
    tmp.replace(readme)
    print("update_readme: README.md result blocks regenerated")
