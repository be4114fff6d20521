"""The tables a client needs besides the configuration's fields, rendered
from `hmcl-export-config --tables` (sim_host/src/apps/client_tables.cpp) for
tools/config_schema.py, which writes them between their markers in
docs/safety.md and docs/formats.md and checks them in CI.

Where the docs say more than the code, a table keeps hand-written columns
(`kept`): the generator owns the rows (one per code or bit the code defines,
none other) and its own columns, and carries each kept cell over from the
row of the same key. A row the code gained has no such cell: it is written
as UNDESCRIBED, and --check refuses that as it refuses a table out of step.
The hand-written "In each state" table of docs/formats.md is only checked:
its rows must name the code's commands, all of them (state_table_problems).
"""
import re
from collections import namedtuple

from doc_table import between, generated_markers, table_cells

UNDESCRIBED = "**not yet described**"

# One generated table: `name` as in its markers, `text` from its begin marker
# to its end marker, `undescribed` the rows whose kept cells are missing.
Section = namedtuple("Section", "name begin end text undescribed")

COMMAND_SOURCE = "core/include/hmcl/control/command.hpp"


def markdown_table(columns, rows):
    """`columns`: (header, alignment) pairs, alignment "-" or "-:"."""
    lines = ["| " + " | ".join(h for h, _ in columns) + " |",
             "|" + "|".join("--:" if a == "-:" else "---" for _, a in columns) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def old_rows(old_section, key):
    """The rows of the first table in `old_section`, by their `key` column."""
    lines = [line for line in old_section.splitlines() if line.startswith("|")]
    if len(lines) < 2:
        return {}
    headers = table_cells(lines[0])
    rows = [dict(zip(headers, table_cells(line))) for line in lines[2:]]
    return {row.get(key): row for row in rows}


def section(name, source, doc, where, intro, columns, rows, kept=()):
    """Table `name` generated from `source`: `rows` hold the generated cells
    (the key first), `kept` the headers carried over from the doc's rows."""
    begin, end = generated_markers(name, source)
    _, old_section, _ = between(doc, begin, end, where, "config_schema")
    prior = old_rows(old_section, columns[0][0])
    undescribed = []
    full_rows = []
    for row in rows:
        carried = [prior.get(row[0], {}).get(header) or UNDESCRIBED for header in kept]
        if UNDESCRIBED in carried:
            undescribed.append(row[0])
        full_rows.append(list(row) + carried)
    table = markdown_table(list(columns) + [(header, "-") for header in kept], full_rows)
    text = "\n".join([begin, ""] + ([intro, ""] if intro else []) + table + ["", end])
    return Section(name, begin, end, text, undescribed)


def code(text):
    return f"`{text}`"


def protections_section(tables, doc, where):
    channels = tables["channels"]
    fault_names = {row["name"] for row in tables["fault_bits"] if row["name"]}
    intro = ("Channels by their index, bit i of `sensors.enabled_mask`: " +
             ", ".join(f"{i} {name}" for i, name in enumerate(channels)) +
             ". A protection without one of its channels is refused with the blob error of its row "
             "(`config::blinds`), at `sensors.enabled_mask`.")
    rows = [(code(p["name"]), ", ".join(channels[c] for c in p["channels"]),
             code(p["latches"]) if p["latches"] in fault_names else p["latches"],
             f"{p['blind_error']['code']} {code(p['blind_error']['name'])}", p["doc"])
            for p in tables["protections"]]
    return section("protections", "core/include/hmcl/safety/protections.hpp", doc, where, intro,
                   [("protection", "-"), ("channels", "-"), ("latches", "-"), ("refused as", "-"), ("checks", "-")],
                   rows)


def relations_section(tables, doc, where):
    intro = ("The relations between fields, in the order they are checked (`config::kRelations`); a failure is "
             "`out_of_range` at the field of its row (`#`, the field table's number).")
    rows = [(str(r["field_number"]), code(r["field"]), r["rule"]) for r in tables["relations"]]
    return section("relations", "core/include/hmcl/config/relations.hpp", doc, where, intro,
                   [("#", "-:"), ("field", "-"), ("rule", "-")], rows)


def code_section(name, source, tables, table, header, doc, where, intro="", kept=()):
    rows = [(str(r["code"]), code(r["name"]), r["meaning"]) for r in tables[table]]
    return section(name, source, doc, where, intro, [(header, "-:"), ("name", "-"), ("meaning", "-")], rows, kept)


def bits_section(name, source, rows, doc, where, intro, kept):
    defined = [(str(r["bit"]), f"0x{r['mask']:04x}", code(r["name"])) for r in rows if r["name"]]
    return section(name, source, doc, where, intro, [("bit", "-:"), ("mask", "-"), ("name", "-")], defined, kept)


def spans(bits):
    """"0–9, 14, 15" for [0, 1, ..., 9, 14, 15]."""
    parts, start = [], None
    for i, bit in enumerate(bits):
        if start is None:
            start = bit
        if i + 1 == len(bits) or bits[i + 1] != bit + 1:
            parts.append(str(start) if start == bit else f"{start}–{bit}" if bit > start + 1 else f"{start}, {bit}")
            start = None
    return ", ".join(parts) if parts else "none"


def fault_bits_section(tables, doc, where):
    rows = tables["fault_bits"]
    supervisor = list(range(tables["supervisor_fault_bits"]))
    firmware = [r["bit"] for r in rows if r["name"] and r["bit"] not in supervisor]
    unused = [r["bit"] for r in rows if not r["name"]]
    intro = (f"Bits {spans(supervisor)}: `safety::faults` (`core/include/hmcl/safety/supervisor.hpp`); bits "
             f"{spans(firmware)}: the firmware's lockout (`firmware/lockout_fault_codes.hpp`); bits "
             f"{spans(unused)} are not used (sent as 0).")
    return bits_section("fault-bits", "core/include/hmcl/safety/supervisor.hpp and firmware/lockout_fault_codes.hpp",
                        rows, doc, where, intro, ["latched when"])


def status_bits_section(tables, doc, where):
    rows = tables["status_bits"]
    reserved = [r["bit"] for r in rows if not r["name"]]
    one = len(reserved) == 1
    intro = (f"Reserved: bit{'' if one else 's'} {spans(reserved)}: a sender sends 0 and a receiver ignores "
             f"{'it' if one else 'them'}, so that a later version can define {'it' if one else 'them'} without "
             "breaking old receivers.")
    return bits_section("status-bits", "core/include/hmcl/control/run_status.hpp", rows, doc, where, intro,
                        ["set while"])


def formats_sections(tables, doc, where):
    """The generated tables of docs/formats.md besides the configuration's."""
    return [
        fault_bits_section(tables, doc, where),
        code_section("commands", COMMAND_SOURCE, tables, "commands", "code", doc, where,
                     kept=["value accepted (a value outside, NaN or ±∞ is `rejected_out_of_range`)",
                           "CommandAck `value`"]),
        code_section("command-results", COMMAND_SOURCE, tables, "command_results", "result", doc, where,
                     intro="`result` of CommandAck (`control::CommandResult`):"),
        code_section("blob-errors", "core/include/hmcl/config/blob_error.hpp", tables, "blob_errors", "`blob_error`",
                     doc, where, intro="`blob_error` of ConfigAck (`config::BlobError`, `config::to_string`):"),
        relations_section(tables, doc, where),
        status_bits_section(tables, doc, where),
    ]


def state_table_problems(tables, doc):
    """What docs/formats.md's hand-written "In each state" table says of
    commands the code does not have, or leaves out: its first column names
    commands (`set_*` a prefix), and every command must be in one row."""
    heading = "**In each state**"
    if heading not in doc:
        return [f"no {heading} table"]
    lines = doc[doc.index(heading):].split("\n\n", 2)[1].splitlines()
    named = [name for line in lines[2:] for name in re.findall(r"`([^`]+)`", table_cells(line)[0])]
    commands = [c["name"] for c in tables["commands"]]

    def covers(name, command):
        return command.startswith(name[:-1]) if name.endswith("*") else command == name

    problems = [f"'{n}' is no command" for n in named if not any(covers(n, c) for c in commands)]
    problems += [f"'{c}' has no row" for c in commands if not any(covers(n, c) for n in named)]
    return problems


def safety_sections(tables, doc, where):
    """The generated tables of docs/safety.md."""
    return [protections_section(tables, doc, where)]
