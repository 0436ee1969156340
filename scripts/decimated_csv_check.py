#!/usr/bin/env python3
"""Checks that every CSV of a new checksum run is a decimation of the old one: the same
header, every row byte-identical to the old row at the same instant, the first and the last
rows kept, and the kept instants k = 0, c, 2c, ... (plus the last) for one stride c per file.
Every other file must be byte-identical.

    scripts/decimated_csv_check.py OLD_DIR NEW_DIR   # the $CHECKSUM_OUT of two checksums.sh runs
"""
import hashlib
import pathlib
import sys


def main(old: pathlib.Path, new: pathlib.Path) -> int:
    bad = 0
    names = sorted(p.relative_to(new) for p in new.rglob("*") if p.is_file())
    old_names = sorted(p.relative_to(old) for p in old.rglob("*") if p.is_file())
    skip = {"SHA256SUMS", "checksums.diff", ".lock"}
    names = [n for n in names if n.name not in skip]
    old_names = [n for n in old_names if n.name not in skip]
    if names != old_names:
        print("file lists differ:", set(names) ^ set(old_names))
        bad += 1
    same = csvs = 0
    for n in names:
        a, b = (old / n).read_bytes(), (new / n).read_bytes()
        if a == b:
            same += 1
            continue
        if n.suffix != ".csv":
            print(f"DIFFERS (not a CSV): {n}")
            bad += 1
            continue
        ol, nl = a.decode().splitlines(), b.decode().splitlines()
        if ol[0] != nl[0]:
            print(f"{n}: header differs")
            bad += 1
            continue
        # Old rows by instant (the first column, t, as written).
        index = {r.split(",", 1)[0]: i for i, r in enumerate(ol[1:])}
        kept = []
        for r in nl[1:]:
            i = index.get(r.split(",", 1)[0])
            if i is None or ol[1 + i] != r:
                print(f"{n}: row {r[:40]}... is not the old row at that instant")
                bad += 1
                break
            kept.append(i)
        else:
            if kept[0] != 0 or kept[-1] != len(ol) - 2:
                print(f"{n}: first or last row missing")
                bad += 1
                continue
            step = kept[1] - kept[0] if len(kept) > 1 else 1
            body = kept[:-1] if kept[-1] % step else kept
            if body != list(range(0, body[-1] + 1, step)):
                print(f"{n}: rows are not every {step}-th")
                bad += 1
                continue
            csvs += 1
            print(f"ok {n}: {len(nl) - 1} of {len(ol) - 1} rows, every {step}-th old row and the last, byte-identical ({hashlib.sha256(b).hexdigest()[:12]})")
    print(f"{same} files byte-identical, {csvs} CSV files decimated exactly, {bad} problems")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])))
