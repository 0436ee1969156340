#!/usr/bin/env python3
"""Checks a change of the study folder layout: every record of the old layout (one
pretty-printed `runs/<index>.json` a run) equals, field by field and bit for bit, the line
of the same index in the new record file `runs/records.jsonl`.

    scripts/compare_records.py OLD_FOLDER NEW_FOLDER [...]   # pairs of study folders

Numbers compare by their IEEE-754 bits (`"NaN"`, `"inf"`, `"-inf"` as the strings the
files hold), whole numbers exactly; objects must have the same keys. Exits 1 on any
difference, naming the run and the field.
"""

import json
import pathlib
import struct
import sys


def bits(x):
    return struct.pack("<d", x).hex()


def diff(a, b, where):
    """The paths where `a` and `b` differ."""
    if type(a) is not type(b):
        return [f"{where}: {a!r} ({type(a).__name__}) vs {b!r} ({type(b).__name__})"]
    if isinstance(a, dict):
        if a.keys() != b.keys():
            return [f"{where}: keys {sorted(a)} vs {sorted(b)}"]
        return [d for k in a for d in diff(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, f"{where}[{i}]")]
    if isinstance(a, float):
        return [] if bits(a) == bits(b) else [f"{where}: {a!r} vs {b!r}"]
    return [] if a == b else [f"{where}: {a!r} vs {b!r}"]


def count(x):
    """The numbers in `x`."""
    if isinstance(x, dict):
        return sum(count(v) for v in x.values())
    if isinstance(x, list):
        return sum(count(v) for v in x)
    return 1 if isinstance(x, (int, float)) and not isinstance(x, bool) else 0


def compare(old, new):
    old_files = sorted((old / "runs").glob("*.json"))
    lines = (new / "runs" / "records.jsonl").read_text().splitlines()
    by_index = {}
    for line in lines:
        r = json.loads(line)
        by_index[r["index"]] = r
    problems = []
    if len(lines) != len(by_index) or len(lines) != len(old_files):
        problems.append(f"{len(old_files)} old files, {len(lines)} lines, {len(by_index)} indices")
    numbers = 0
    for f in old_files:
        r = json.loads(f.read_text())
        numbers += count(r)
        if r["index"] not in by_index:
            problems.append(f"{f.name}: no line of index {r['index']}")
            continue
        problems += diff(r, by_index[r["index"]], f"run {r['index']}")
    print(f"{old} vs {new}: {len(old_files)} records, {numbers} numbers, {len(problems)} differences")
    for p in problems[:20]:
        print("  " + p)
    return not problems


def main(args):
    if not args or len(args) % 2:
        sys.exit(__doc__)
    pairs = zip(args[0::2], args[1::2])
    ok = all([compare(pathlib.Path(a), pathlib.Path(b)) for a, b in pairs])
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main(sys.argv[1:])
