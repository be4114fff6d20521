#!/usr/bin/env python3
"""Checks the layout rules of docs/architecture.md §1.

Fails (exit 1, one line per finding, naming file and line) when
  * an include runs up the floors core <- hal <- boards <- firmware <- sim_host
    (a file may include its own floor and the ones below it);
  * inside sim_host, an include runs up its rooms
    apps -> fit, replay -> run -> drive -> scenario -> plant, files,
    or a source or header stands outside a room;
  * a source or header in core/, hal/, boards/, firmware/ or sim_host/ has
    more than 400 lines (tests/ and generated tables aside).

An include is judged by the file it resolves to: next to the including file
first, then in the repository's include folders (as the build finds it).

    tools/check_layout.py [--root DIR]
"""

import argparse
import pathlib
import re
import sys

MAX_LINES = 400
FLOORS = ["core", "hal", "boards", "firmware", "sim_host"]  # bottom first
SOURCE_SUFFIXES = {".hpp", ".cpp", ".h", ".c"}

# sim_host's rooms, bottom first; a room may include its own floor and below.
SIM_ROOM_FLOORS = {
    "plant": 0, "files": 0,
    "scenario": 1,
    "drive": 2,
    "run": 3,
    "fit": 4, "replay": 4,
    "apps": 5,
}

# Written by tools, not by hand: their length is the data's.
GENERATED = {
    "boards/stm32f746g-disco/include/hmcl/boards/stm32f746g_disco/default_config_blob.hpp",
}

# Over the limit and not yet split: none (no file may join this list).
ALLOWED_OVER_LIMIT: set = set()

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def sources(root):
    for floor in FLOORS:
        for path in sorted((root / floor).rglob("*")):
            if path.suffix in SOURCE_SUFFIXES and path.is_file():
                yield path


def include_roots(root):
    roots = [root]  # "firmware/config_store.hpp"
    for floor in FLOORS:
        roots += sorted(p for p in (root / floor).rglob("include") if p.is_dir())
    return roots


def resolve(including, name, roots):
    for folder in [including.parent] + roots:
        candidate = folder / name
        if candidate.is_file():
            return candidate.resolve()
    return None  # a system or third-party header


def floor_of(relative):
    return FLOORS.index(relative.parts[0])


def sim_room_of(relative):
    """The sim_host room of a file, None if it stands outside one."""
    parts = relative.parts
    if parts[:4] == ("sim_host", "include", "hmcl", "sim") and len(parts) > 5:
        return parts[4]
    if parts[:2] == ("sim_host", "src") and len(parts) > 3:
        return parts[2]
    return None


def check(root):
    problems = []
    roots = include_roots(root)
    for path in sources(root):
        relative = path.relative_to(root)
        text = path.read_text(encoding="utf-8", errors="replace").splitlines()
        key = relative.as_posix()
        if key not in GENERATED and key not in ALLOWED_OVER_LIMIT and len(text) > MAX_LINES:
            problems.append(f"{key}:{len(text)}: {len(text)} lines, more than {MAX_LINES}")
        room = None
        if relative.parts[0] == "sim_host":
            room = sim_room_of(relative)
            if room not in SIM_ROOM_FLOORS:
                problems.append(f"{key}:1: not in one of sim_host's rooms ({', '.join(sorted(SIM_ROOM_FLOORS))})")
                room = None
        for number, line in enumerate(text, start=1):
            match = INCLUDE.match(line)
            if not match:
                continue
            target = resolve(path, match.group(1), roots)
            if target is None or not target.is_relative_to(root.resolve()):
                continue
            target_relative = target.relative_to(root.resolve())
            if target_relative.parts[0] not in FLOORS:
                continue
            if floor_of(target_relative) > floor_of(relative):
                problems.append(f"{key}:{number}: {relative.parts[0]} includes {target_relative.as_posix()}, "
                                f"from {target_relative.parts[0]} above it")
                continue
            target_room = sim_room_of(target_relative) if target_relative.parts[0] == "sim_host" else None
            if room and target_room in SIM_ROOM_FLOORS and SIM_ROOM_FLOORS[target_room] > SIM_ROOM_FLOORS[room]:
                problems.append(f"{key}:{number}: sim_host room {room} includes {target_relative.as_posix()}, "
                                f"from room {target_room} above it")
    return problems


def stale_allowances(root):
    """Allow-listed files that are gone or back under the limit: to be taken off the list."""
    for key in sorted(ALLOWED_OVER_LIMIT):
        path = root / key
        if not path.is_file() or len(path.read_text(encoding="utf-8", errors="replace").splitlines()) <= MAX_LINES:
            yield key


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parent.parent)
    root = parser.parse_args().root.resolve()
    for key in stale_allowances(root):
        print(f"note: {key} is no longer over {MAX_LINES} lines: take it off ALLOWED_OVER_LIMIT")
    problems = check(root)
    for problem in problems:
        print(problem)
    if problems:
        print(f"check_layout: {len(problems)} problem(s) (docs/architecture.md §1)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
