"""The largest differences between two `master run` CSVs of one layout.

    python3 bench/compare_runs.py OLD.csv NEW.csv

For comparing two builds of the FMUs: run the same layout twice, once
pointing at each set of FMUs (e.g. with <record interval="0.01"
variables="*"/> to see every output), then compare. Prints whether the
files are bit-identical, the largest difference of any position column
(names ending in .x, .y or .z: centres of mass, hubs, hinge points), in
m, and the largest difference of any other column relative to that
column's range in the old run. Exits 1 if the columns or rows differ in
number or name.
"""

import csv
import sys


def load(path):
    with open(path, newline="") as f:
        rows = csv.reader(f)
        head = next(rows)
        return head, [[float(v) for v in row] for row in rows]


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: compare_runs.py OLD.csv NEW.csv")
    head_a, a = load(sys.argv[1])
    head_b, b = load(sys.argv[2])
    if head_a != head_b or len(a) != len(b):
        print(f"different runs: {len(head_a)} / {len(head_b)} columns, {len(a)} / {len(b)} rows")
        sys.exit(1)
    position = {i for i, h in enumerate(head_a) if h.rsplit(".", 1)[-1] in ("x", "y", "z")}
    worst_position = (0.0, "-")
    worst_other = (0.0, "-", 0.0, 0.0)
    for i, name in enumerate(head_a):
        if name == "time":
            continue
        diff = max(abs(ra[i] - rb[i]) for ra, rb in zip(a, b))
        if i in position:
            worst_position = max(worst_position, (diff, name))
            continue
        column = [r[i] for r in a]
        span = max(column) - min(column)
        relative = diff / span if span > 0 else (0.0 if diff == 0 else float("inf"))
        if relative > worst_other[0]:
            worst_other = (relative, name, diff, span)
    print(f"{len(a)} rows, {len(head_a)} columns ({len(position)} positions); bit-identical: {a == b}")
    print(f"largest position difference: {worst_position[0]:.3g} m ({worst_position[1]})")
    rel, name, diff, span = worst_other
    print(f"largest other difference: {rel:.3g} of the range ({name}: {diff:.3g} of {span:.3g})")


if __name__ == "__main__":
    main()
