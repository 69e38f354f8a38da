#!/usr/bin/env python3
"""Compares two tcpcal summary.json files apart from timing.

Usage: compare_summaries.py A/summary.json B/summary.json [EXPECTED_TRIALS]

The timing fields are the top-level `elapsed_s` and `trials_per_s` (src/report/summary_json.rs);
everything else must be equal, numbers bit for bit (JSON numbers are read as Python floats and
ints, which round-trip tcpcal's shortest float representation exactly). With EXPECTED_TRIALS,
both files must also report that many trials, so two empty results cannot pass. Prints every
difference by its path and exits 1 if there is one, 2 on unreadable input.
"""
import json
import sys

TIMING = ("elapsed_s", "trials_per_s")


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            value = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"compare_summaries: cannot read {path}: {e}")
    if not isinstance(value, dict):
        sys.exit(f"compare_summaries: {path}: not a JSON object")
    for key in TIMING:
        value.pop(key, None)
    return value


def differences(a, b, path):
    """Yields (path, a, b) for every place where a and b differ."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            sub = f"{path}.{key}" if path else key
            if key not in a or key not in b:
                yield sub, a.get(key, "<missing>"), b.get(key, "<missing>")
            else:
                yield from differences(a[key], b[key], sub)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path} (length)", len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from differences(x, y, f"{path}[{i}]")
    elif type(a) is not type(b) or a != b:
        yield path, a, b


def main():
    if len(sys.argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    found = list(differences(a, b, ""))
    if len(sys.argv) == 4:
        want = int(sys.argv[3])
        for name, v in ((sys.argv[1], a), (sys.argv[2], b)):
            if v.get("trials") != want:
                found.append((f"trials of {name}", v.get("trials"), want))
    for path, x, y in found:
        print(f"  {path}: {x!r} != {y!r}")
    if found:
        print(f"{len(found)} difference(s) between {sys.argv[1]} and {sys.argv[2]}")
        sys.exit(1)
    leaves = sum(1 for _ in leaves_of(a))
    print(f"identical apart from {', '.join(TIMING)}: {leaves} values compared")


def leaves_of(v):
    if isinstance(v, dict):
        for x in v.values():
            yield from leaves_of(x)
    elif isinstance(v, list):
        for x in v:
            yield from leaves_of(x)
    else:
        yield v


if __name__ == "__main__":
    main()
