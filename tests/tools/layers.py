#!/usr/bin/env python3
"""The layer rule of docs/architecture.md ("Layers"), checked against the code.

Reads the table of rooms (folder, library or program, the rooms it may include), and fails
when a file of a room includes a skein header of a room the table does not allow (directly
or through the rooms it allows), or when a room's folder holds code the table does not name.
CMake enforces the same rule at build time through include paths; this keeps the doc true.

usage: layers.py SOURCE_DIR
"""
import pathlib
import re
import sys

src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
doc = (src / "docs/architecture.md").read_text()
section = doc[doc.index("## Layers"):]
section = section[:section.index("\n## ", 1)]
row = re.compile(r"^\| `(\w+)/` \(`([\w-]+)`\) \| [^|]* \| ([^|]*) \|$")
rows = {}  # (folder, is_library) -> allowed rooms
for line in section.splitlines():
    m = row.match(line)
    if not m:
        continue
    folder, target, allowed = m.groups()
    library = target.startswith("skein_")
    rows[(folder, library)] = set(re.findall(r"\b[a-z]+\b", allowed))
rooms = {f for f, _ in rows}
if not rows:
    sys.exit("layers: no table of rooms found in docs/architecture.md")


def closure(key):
    seen, todo = set(), [key]
    while todo:
        k = todo.pop()
        for r in rows.get(k, ()):
            if r in rooms and r not in seen:
                seen.add(r)
                todo.append((r, True))
    return seen


failures, checked = [], 0
include = re.compile(r'^\s*#\s*include\s+[<"]skein/(\w+)/')
for folder in sorted(rooms):
    for path in sorted((src / folder).rglob("*")):
        if path.suffix not in (".hpp", ".cpp", ".h", ".c"):
            continue
        rel = path.relative_to(src / folder)
        library = rel.parts[0] in ("include", "src") or (folder, False) not in rows
        key = (folder, library)
        if key not in rows:
            failures.append(f"{path.relative_to(src)}: the table has no {'library' if library else 'program'} row for {folder}/")
            continue
        allowed = closure(key) | ({folder} if library else set())
        if not library and (folder, True) in rows:
            allowed.add(folder)  # a program includes its own room's library
        checked += 1
        for n, line in enumerate(path.read_text().splitlines(), 1):
            m = include.match(line)
            if m and m.group(1) not in allowed:
                failures.append(f"{path.relative_to(src)}:{n}: includes skein/{m.group(1)}/, "
                                f"which {folder}/ may not (it may: {', '.join(sorted(allowed)) or 'none'})")
for f in failures:
    print("layers:", f)
if failures:
    sys.exit(1)
print(f"layers: {checked} files in {len(rooms)} rooms, every include allowed by docs/architecture.md")
