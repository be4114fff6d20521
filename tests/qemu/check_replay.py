#!/usr/bin/env python3
"""Replays a link log with hmcl-replay --check and passes only if every one of
the expected periods was replayed and every ValveCommand matched, bit for
bit, AND the log came from the expected board (and, with
--calibration-reports, held K CalibrationReports that equal the replay's).

usage: check_replay.py HMCL_REPLAY LOG --board NAME --periods N [--calibration-reports K]

The board is checked twice: in the log itself (its first frame must be a
Hello whose board_id is NAME's, decoded here from docs/formats.md
independently of hmcl-replay: COBS, version 2, type 0x07, CRC-16/CCITT-FALSE,
board_id at payload offset 7) and in hmcl-replay's --summary ("board").
Exit 0 when all holds, 1 otherwise (each reason printed).
"""
import json
import os
import subprocess
import sys
import tempfile

BOARD_IDS = {"stm32f746g-disco": 1, "qemu-mps2-an500": 2, "host-simulation": 3}
HELLO = 0x07
HEADER, CRC = 6, 2


def cobs_decode(data):
    out, i = bytearray(), 0
    while i < len(data):
        code = data[i]
        if code == 0 or i + code > len(data):
            raise ValueError(f"bad COBS code {code} at {i}")
        out += data[i + 1:i + code]
        i += code
        if code < 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def crc16_ccitt_false(data):
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def hello_board_id(log_path):
    """The board_id of the log's first frame, which must be a Hello."""
    with open(log_path, "rb") as f:
        head = f.read(64)
    if 0 not in head:
        raise ValueError("no frame delimiter in the first 64 bytes")
    frame = cobs_decode(head[:head.index(0)])
    if len(frame) != HEADER + 8 + CRC:
        raise ValueError(f"first frame is {len(frame)} bytes, a Hello is {HEADER + 8 + CRC}")
    if frame[0] != 2 or frame[1] != HELLO:
        raise ValueError(f"first frame is version {frame[0]} type 0x{frame[1]:02X}, not a version-2 Hello")
    if crc16_ccitt_false(frame[:-CRC]) != frame[-2] | frame[-1] << 8:
        raise ValueError("first frame's CRC does not match")
    return frame[HEADER + 7]


def main():
    args = sys.argv[1:]
    try:
        replay, log = args[0], args[1]
        options = dict(zip(args[2::2], args[3::2]))
        board, periods = options["--board"], int(options["--periods"])
        calibration_reports = int(options.get("--calibration-reports", "0"))
    except (IndexError, KeyError, ValueError):
        sys.exit(__doc__)
    problems = []

    if not os.path.isfile(log):
        print(f"FAIL: {log} not found (the run that writes it must have passed)")
        return 1
    try:
        board_id = hello_board_id(log)
        if board_id != BOARD_IDS[board]:
            problems.append(f"the log's Hello says board_id {board_id}, expected {BOARD_IDS[board]} ({board})")
        else:
            print(f"ok: the log's Hello names board_id {board_id} ({board})")
    except ValueError as e:
        problems.append(f"the log does not start with a Hello: {e}")

    with tempfile.TemporaryDirectory() as scratch:
        summary_path = os.path.join(scratch, "replay.json")
        run = subprocess.run([replay, log, "--check", "--summary", summary_path],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        print(run.stdout, end="")
        if run.returncode != 0:
            problems.append(f"hmcl-replay exited with {run.returncode}, expected 0")
        summary = {}
        if os.path.isfile(summary_path):
            with open(summary_path) as f:
                summary = json.load(f)
        else:
            problems.append("hmcl-replay wrote no --summary")
    expected = {"board": board, "periods": periods, "compared": periods, "mismatches": 0,
                "bad_frames": 0, "fault_records": 0, "calibration_reports": calibration_reports}
    for key, value in expected.items():
        if summary and summary.get(key) != value:
            problems.append(f"replay summary: {key} = {summary.get(key)!r}, expected {value!r}")
    if "bit for bit" not in run.stdout:
        problems.append("hmcl-replay did not report 'bit for bit'")

    for p in problems:
        print(f"FAIL: {p}")
    if not problems:
        print(f"ok: {periods} periods from {board}, every ValveCommand bit for bit")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
