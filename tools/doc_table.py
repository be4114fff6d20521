"""A generated table in a document: the text between two marker lines,
replaced whole by the tool that makes it (tools/fit_presets.py,
tools/sensor_sensitivity.py)."""
import sys
from pathlib import Path


def publish_table(path, begin: str, end: str, text: str, tool: str):
    """Writes `text` (which starts with `begin` and ends with `end`) over the
    table between the markers in `path`, or prints it when `path` is None;
    exits naming `tool` if the markers are missing."""
    if path is None:
        print(text)
        return
    path = Path(path)
    doc = path.read_text()
    if begin not in doc or end not in doc:
        sys.exit(f"{tool}: {path} has no '{begin}' … '{end}' markers")
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + text + tail)
    print(f"{tool}: table written to {path}")
