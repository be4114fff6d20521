"""The common part of the tools that measure with hmcl-sim and write a table
into a doc between its BEGIN and END markers (the markers are part of the
block the tools write)."""
import argparse
import sys
from pathlib import Path


def replace_marked(path: Path, begin: str, end: str, block: str, tool: str):
    """Writes `block` (which starts with `begin` and ends with `end`) over the marked block of `path`."""
    doc = path.read_text()
    if begin not in doc or end not in doc:
        sys.exit(f"{tool}: {path} has no '{begin}' … '{end}' markers")
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + block + tail)
    print(f"{tool}: table written to {path}")


def table_tool_main(description: str, tool: str, begin: str, end: str, make_table):
    """`tool HMCL_SIM [--update DOC]`: prints make_table(HMCL_SIM), or writes it into DOC."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("sim", help="the built hmcl-sim")
    parser.add_argument("--update", type=Path, help="the file whose table to replace (docs/control.md)")
    args = parser.parse_args()
    text = make_table(args.sim)
    if args.update:
        replace_marked(args.update, begin, end, text, tool)
    else:
        print(text)
