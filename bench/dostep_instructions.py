"""Instructions per fmi2DoStep of each FMU, from a callgrind profile of the master.

    valgrind --tool=callgrind --callgrind-out-file=cg.out \
        target/release/master bench --serial --repeat 1 --stop 20 --no-record
    python3 bench/dostep_instructions.py cg.out

The FMUs run their x86-64-v3 build where the CPU has it; valgrind does not
know every AVX instruction, so if it stops a run with SIGILL, count the
baseline build (`SOWING_FMI_BASELINE=1 valgrind ...`).

callgrind counts instructions, which a busy machine does not disturb (wall
times on a shared machine vary by tens of per cent). The FMUs' shared-library
functions have the same names, so callgrind_annotate merges them; this reads
the call edges into each library's fmi2DoStep (the "cob" object of the call)
and prints, per FMU, the calls and the inclusive instructions per call.
"""

import re
import sys


def per_object(path):
    objects, names, totals = {}, {}, {}
    lines = open(path).read().splitlines()
    callee_object = None
    i = 0
    while i < len(lines):
        line = lines[i]
        m = re.match(r"(c?)ob=\((\d+)\)(.*)", line)
        if m:
            if m.group(3).strip():
                objects[m.group(2)] = m.group(3).strip().split("/")[-1]
            callee_object = m.group(2) if m.group(1) else None
            i += 1
            continue
        m = re.match(r"(c?)fn=\((\d+)\)(.*)", line)
        if m:
            if m.group(3).strip():
                names[m.group(2)] = m.group(3).strip()
            if m.group(1) and names[m.group(2)] == "fmi2DoStep":
                j = i + 1
                while not lines[j].startswith("calls="):
                    j += 1
                calls = int(lines[j].split("=")[1].split()[0])
                # the cost is the line's last field (with --dump-instr=yes
                # the position comes first as an address and a line)
                cost = int(lines[j + 1].split()[-1])
                key = objects.get(callee_object, "?")
                total = totals.setdefault(key, [0, 0])
                total[0] += calls
                total[1] += cost
                i = j + 2
                continue
            if not m.group(1):
                callee_object = None
        i += 1
    return totals


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: dostep_instructions.py CALLGRIND_OUT")
    totals = per_object(sys.argv[1])
    if not totals:
        sys.exit(f"{sys.argv[1]}: no call of fmi2DoStep in this profile")
    for name, (calls, cost) in sorted(totals.items()):
        print(f"{name:14s} {calls:8d} calls  {cost / calls:8.0f} instructions per fmi2DoStep")


if __name__ == "__main__":
    main()
