#!/usr/bin/env python3
"""Keeps what the code's tables derive outside C++ in step with them: from
the configuration's field table (core/include/hmcl/config/field_table.hpp)
the keys and defaults of sim_host/scenarios/defaults.json, and in
docs/formats.md the field table and the board's default blob value by value
(decoded from the committed default_config_blob.hpp with the table's layout,
so a client can rebuild it byte for byte from the docs); and every other
table a client needs (tools/client_tables.py): in docs/safety.md the
protections and their channels, in docs/formats.md the fault-code and status
bits, the commands and their results, the blob errors and the relations
between configuration fields.

    tools/config_schema.py EXPORT_CONFIG --update   # rewrite both from the table
    tools/config_schema.py EXPORT_CONFIG --check    # exit 1, naming what differs

EXPORT_CONFIG is the built hmcl-export-config; its --schema prints the field
table, its --tables the others. CI runs --check (tests/CMakeLists.txt), so a
field, a command, a bit or an error added to the code without running --update
(and, where a table keeps hand-written columns, writing its row) fails the
build's tests.
"""
import json
import re
import struct
import subprocess
import sys
from pathlib import Path

import client_tables
from doc_table import generated_markers, replace_between

ROOT = Path(__file__).resolve().parent.parent
DEFAULTS = ROOT / "sim_host/scenarios/defaults.json"
FORMATS = ROOT / "docs/formats.md"
SAFETY = ROOT / "docs/safety.md"
BEGIN, END = generated_markers("field-table", "core/include/hmcl/config/field_table.hpp")
DEFAULT_BLOB_SOURCE = "boards/stm32f746g-disco/include/hmcl/boards/stm32f746g_disco/default_config_blob.hpp"
DEFAULT_BLOB = ROOT / DEFAULT_BLOB_SOURCE
BLOB_BEGIN, BLOB_END = generated_markers("default-blob", DEFAULT_BLOB_SOURCE)

KEY_UNITS = {"si": "", "mmhg": "mmHg", "ml": "ml", "litre": "l", "ml_per_s": "ml/s", "dyn_s_cm5": "dyn·s/cm⁵",
             "choice": "", "mmhg_above_atmosphere": "mmHg above atmospheric"}


def dump(value, indent=0):
    """defaults.json's layout: objects one key a line, arrays of numbers on one line."""
    pad = "  " * indent
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f'{pad}  {json.dumps(k)}: {dump(v, indent + 1)}' for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if any(isinstance(v, (list, dict)) for v in value):
            items = [pad + "  " + dump(v, indent + 1) for v in value]
            return "[\n" + ",\n".join(items) + "\n" + pad + "]"
        return "[" + ", ".join(dump(v) for v in value) + "]"
    return json.dumps(value, ensure_ascii=False)


def key_default(field, choices):
    value = field["default"]
    if field["key_unit"] == "choice":
        return choices[field["key"]][int(value)]
    whole = field["path"].startswith("safety.max_") and field["path"].endswith("_steps")
    return int(value) if whole else float(value)


def updated_defaults(schema, defaults):
    for field in schema["fields"]:
        if field["key"] is None:
            continue
        node = defaults
        *parents, leaf = field["key"].split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = key_default(field, schema["choices"])
    return defaults


def number(value):
    if value is None:
        return "∞"
    return f"{value:g}"


def range_text(field):
    if field["bounds"] == "unchecked":
        return "rules in validate()"
    lo, hi = number(field["lo"]), number(field["hi"])
    if field["lo"] is None:
        lo = "−∞"
    return f"{field['bounds'][0]}{lo}, {hi}{field['bounds'][1]}"


def field_table(schema):
    lines = [
        BEGIN,
        "",
        f"Format version {schema['format_version']} (a board still reads {schema['oldest_format_version']}, "
        f"its newer fields at their defaults): {schema['blob_bytes']} bytes, payload {schema['payload_bytes']}. "
        "`#` is the field's number in ConfigAck and decode errors; offsets are of the newest format; "
        "records (`sensors.channels`, `valves`) are interleaved element by element. A range is in the key's "
        "unit (in the member's SI unit for derived fields); the board checks the same range in SI and in binary32: "
        "the bound, converted to SI, rounded to the nearest float, against the value as the float it is stored as, "
        "so a value that rounds to the same float as a decimal bound is on it (9.7's float is 9.69999981, and "
        "9.6999999 is stored as that float: taken by [9.7, 9.9]). `bench.compressor_mmhg` is gauge, "
        "`bench.compressor_pressure_pa` absolute: the key plus `bench.atmospheric_pressure_pa` of the same "
        "configuration (field 5); its range is checked on that difference (a relation, above).",
        "",
        "| # | field | × | bytes | offset | unit | since | scenario key | range | default | meaning |",
        "|--:|-------|--:|------:|-------:|------|------:|--------------|-------|--------:|---------|",
    ]
    for f in schema["fields"]:
        key = "—" if f["key"] is None else f"`{f['key']}`" + (f" ({KEY_UNITS[f['key_unit']]})" if KEY_UNITS[f["key_unit"]] else "")
        if f["key_unit"] == "choice":
            rng = " \\| ".join(schema["choices"][f["key"]])
            default = schema["choices"][f["key"]][int(f["default"])]
        else:
            rng = range_text(f)
            default = "—" if f["key"] is None else number(f["default"])
        lines.append(f"| {f['number']} | `{f['path']}` | {f['count']} | {f['wire_bytes']} | {f['first_offset']} | "
                     f"{f['si_unit']} | {f['since']} | {key} | {rng} | {default} | {f['doc']} |")
    lines += ["", END]
    return "\n".join(lines)


def shortest_f32(bits):
    """The shortest decimal that reads back as this binary32 value."""
    value = struct.unpack("<f", struct.pack("<I", bits))[0]
    for digits in range(1, 10):
        text = f"{value:.{digits}g}"
        if struct.pack("<f", float(text)) == struct.pack("<I", bits):
            if "e+" in text and float(text).is_integer():
                text = str(int(float(text)))  # 20, not 2e+01
            return text
    return repr(value)


def element_offsets(schema):
    """Offset of every element of every field: a record (fields of one count
    whose elements interleave, e.g. sensors.channels) strides by the record's
    size, any other array by its element size."""
    fields = schema["fields"]
    offsets = {}
    i = 0
    while i < len(fields):
        first = fields[i]
        group = [first]
        end = first["first_offset"] + first["count"] * first["wire_bytes"]
        j = i + 1
        while j < len(fields) and fields[j]["count"] == first["count"] and fields[j]["first_offset"] < end:
            group.append(fields[j])
            j += 1
        stride = sum(f["wire_bytes"] for f in group)
        for f in group:
            offsets[f["number"]] = [f["first_offset"] + k * stride for k in range(f["count"])]
        i = j
    return offsets


def default_blob_bytes():
    text = DEFAULT_BLOB.read_text()
    body = text[text.index("{{", text.index("kDefaultConfigBlob{")) + 2:]
    return bytes(int(h, 16) for h in re.findall(r"0x[0-9a-fA-F]+", body[:body.index("}}")]))


def default_blob_table(schema):
    blob = default_blob_bytes()
    if len(blob) != schema["blob_bytes"]:
        raise SystemExit(f"config_schema: {DEFAULT_BLOB} holds {len(blob)} bytes, the format {schema['blob_bytes']}")
    offsets = element_offsets(schema)
    widths = {f["number"]: f["wire_bytes"] for f in schema["fields"]}
    covered = sorted((at, widths[n]) for n, ats in offsets.items() for at in ats)
    position = 8  # after magic, format_version, blob_length
    for at, width in covered:
        if at != position:
            raise SystemExit(f"config_schema: the layout leaves a gap or an overlap at byte {position}")
        position += width
    if position != len(blob) - 2:
        raise SystemExit("config_schema: the layout does not end at the CRC")
    crc = struct.unpack_from("<H", blob, len(blob) - 2)[0]
    lines = [
        BLOB_BEGIN,
        "",
        f"The board's built-in default blob (`kDefaultConfigBlob`, the pv scenario exported by "
        f"`hmcl-export-config`), value by value as stored: every value in the field's SI unit (the table "
        f"above), floats as the shortest decimal that reads back as the same binary32, arrays in element "
        f"order (`valve_characteristic.fraction`: one group of 12 currents per pressure row, rows separated "
        f"by `;`), choices as their index. Header `48 4d 43 47` (`HMCG`), format "
        f"{blob[4] | blob[5] << 8}, length {blob[6] | blob[7] << 8}; CRC-16 0x{crc:04x} over the "
        f"{len(blob) - 2} bytes before it. Written out in the table's order with the offsets above, these "
        f"values are the blob byte for byte (tools/config_schema.py --check decodes the committed header "
        f"with the table's layout to keep this in step).",
        "",
        "| # | field | value(s) in the default blob |",
        "|--:|-------|------------------------------|",
    ]
    for f in schema["fields"]:
        values = []
        for at in offsets[f["number"]]:
            if f["wire_bytes"] == 4:
                values.append(shortest_f32(struct.unpack_from("<I", blob, at)[0]))
            elif f["wire_bytes"] == 2:
                values.append(str(struct.unpack_from("<H", blob, at)[0]))
            else:
                values.append(str(blob[at]))
        if f["path"] == "valve_characteristic.fraction":
            text = "; ".join(", ".join(values[r * 12:(r + 1) * 12]) for r in range(len(values) // 12))
        else:
            text = ", ".join(values)
        lines.append(f"| {f['number']} | `{f['path']}` | {text} |")
    lines += ["", BLOB_END]
    return "\n".join(lines)


def configuration_sections(schema):
    return [client_tables.Section("field-table", BEGIN, END, field_table(schema), []),
            client_tables.Section("default-blob", BLOB_BEGIN, BLOB_END, default_blob_table(schema), [])]


def regenerated(path, text, sections):
    """`text` with every section rewritten, and the names of those that were out of step."""
    stale = []
    for s in sections:
        new = replace_between(text, s.begin, s.end, s.text, path, "config_schema")
        if new != text:
            stale.append(s.name)
        text = new
    return text, stale


def export(export_config, option):
    return json.loads(subprocess.run([export_config, option], check=True, capture_output=True, text=True).stdout)


def main():
    if len(sys.argv) != 3 or sys.argv[2] not in ("--update", "--check"):
        raise SystemExit(__doc__)
    schema, tables = export(sys.argv[1], "--schema"), export(sys.argv[1], "--tables")
    defaults_text = DEFAULTS.read_text()
    docs = {DEFAULTS: (defaults_text, dump(updated_defaults(schema, json.loads(defaults_text))) + "\n",
                       ["keys and defaults"])}
    formats_text, safety_text = FORMATS.read_text(), SAFETY.read_text()
    formats_sections = configuration_sections(schema) + client_tables.formats_sections(tables, formats_text, FORMATS)
    safety_sections = client_tables.safety_sections(tables, safety_text, SAFETY)
    for path, text, sections in ((FORMATS, formats_text, formats_sections), (SAFETY, safety_text, safety_sections)):
        new, stale = regenerated(path, text, sections)
        docs[path] = (text, new, stale)
    stale = [f"{p.relative_to(ROOT)} ({', '.join(names)})" for p, (old, new, names) in docs.items() if old != new]
    undescribed = [f"{s.name}: {', '.join(s.undescribed)}" for s in formats_sections + safety_sections if s.undescribed]
    if sys.argv[2] == "--update":
        for path, (_, new, _) in docs.items():
            path.write_text(new)
        print("config_schema: " + ("; ".join(stale) + " rewritten" if stale else "already in step"))
        if undescribed:
            print(f"config_schema: write the rows marked {client_tables.UNDESCRIBED} ({'; '.join(undescribed)})")
        return 0
    failed = False
    if stale:
        print("config_schema: out of step with the code: " + "; ".join(stale) +
              " (run tools/config_schema.py build/host/sim_host/hmcl-export-config --update)", file=sys.stderr)
        failed = True
    if undescribed:
        print(f"config_schema: rows without their hand-written columns ({client_tables.UNDESCRIBED}): " +
              "; ".join(undescribed), file=sys.stderr)
        failed = True
    in_each_state = client_tables.state_table_problems(tables, formats_text)
    if in_each_state:
        print("config_schema: docs/formats.md's 'In each state' table: " + "; ".join(in_each_state), file=sys.stderr)
        failed = True
    if failed:
        return 1
    print("config_schema: defaults.json, docs/formats.md and docs/safety.md match the code's tables")
    return 0


if __name__ == "__main__":
    sys.exit(main())
