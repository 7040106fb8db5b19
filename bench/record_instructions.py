"""Instructions per recorded row, from a callgrind profile of a master run.

    valgrind --tool=callgrind --callgrind-out-file=cg.out \
        target/release/master run layouts/tractor-hopper-seeder.xml --stop 20 --out r.csv
    python3 bench/record_instructions.py cg.out 106

callgrind counts instructions, which a busy machine does not disturb. This
reads the call edges into the CSV writer's `sample` (formatting a row into
its block and the one `write` call; the kernel's side of the write is not
counted) and into `System::record` (fetching the recorded values, one
fmi2GetReal per element, and the hinges' forces), and prints the calls and
the inclusive instructions per call, per row and, given the values per row
(the columns after `time`), per value.
"""

import re
import sys

PARTS = {
    "format + write": "CsvObserver<W> as master::observe::Observer>::sample",
    "fetch": "master::coupling::algorithm::System::record",
}


def per_function(path):
    names, totals = {}, {}
    lines = open(path).read().splitlines()
    i = 0
    while i < len(lines):
        m = re.match(r"(c?)fn=\((\d+)\)(.*)", lines[i])
        if m:
            if m.group(3).strip():
                names[m.group(2)] = m.group(3).strip()
            name = names.get(m.group(2), "")
            part = next((k for k, v in PARTS.items() if v in name), None)
            if m.group(1) and part:
                j = i + 1
                while not lines[j].startswith("calls="):
                    j += 1
                total = totals.setdefault(part, [0, 0])
                total[0] += int(lines[j].split("=")[1].split()[0])
                total[1] += int(lines[j + 1].split()[-1])
                i = j + 2
                continue
        i += 1
    return totals


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit("usage: record_instructions.py CALLGRIND_OUT [VALUES_PER_ROW]")
    values = int(sys.argv[2]) + 1 if len(sys.argv) == 3 else None
    totals = per_function(sys.argv[1])
    if not totals:
        sys.exit(f"{sys.argv[1]}: no recorded row in this profile")
    whole = 0
    for part in PARTS:
        calls, cost = totals.get(part, (0, 0))
        if not calls:
            continue
        whole += cost / calls
        each = f"  {cost / calls / values:6.0f} per value" if values else ""
        print(f"{part:15s} {calls:7d} rows  {cost / calls:8.0f} instructions per row{each}")
    each = f"  {whole / values:6.0f} per value" if values else ""
    print(f"{'recording':15s} {'':12s}{whole:8.0f} instructions per row{each}")


if __name__ == "__main__":
    main()
