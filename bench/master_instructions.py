"""The master's own instructions per macro step, from two callgrind profiles.

    for s in 10 20; do
        valgrind --tool=callgrind --callgrind-out-file=cg$s.out \
            target/release/master bench --serial --repeat 1 --stop $s --no-record
    done
    python3 bench/master_instructions.py cg10.out 10000 cg20.out 20000

Each profile's instructions are split into those inside the FMUs (every call
from outside an FMU's shared library into one, inclusive: fmi2DoStep,
fmi2GetReal, fmi2SetReal with what they call) and the rest: the master, with
the standard library and libc work it asks for. The difference between the
two profiles, over the difference of their macro steps, is the cost per
step with everything before and after the stepping loop (unzipping, hashing,
parsing, instantiation, initialization) cancelled out. callgrind counts
instructions, which a busy machine does not disturb.

Also prints the master's functions with the most self instructions per step.
"""

import re
import sys


def profile(path):
    """(total, inside FMUs, self cost by (object, function)) of one profile."""
    objects, names = {}, {}
    fmu = lambda ob: "/binaries/" in objects.get(ob, "")
    total = inside = 0
    own = {}
    ob = fn = cob = None
    pending_call = False
    for line in open(path):
        if pending_call:
            pending_call = False
            cost = int(line.split()[1])
            if fmu(cob if cob is not None else ob) and not fmu(ob):
                inside += cost
            cob = None
            continue
        m = re.match(r"(c?)(ob|fn)=\((\d+)\)(.*)", line)
        if m:
            call, kind, ident, name = m.groups()
            table = objects if kind == "ob" else names
            if name.strip():
                table[ident] = name.strip()
            if kind == "ob":
                if call:
                    cob = ident
                else:
                    ob, cob = ident, None
            elif not call:
                fn = ident
            continue
        if line.startswith("calls="):
            pending_call = True
            continue
        if line[:1].isdigit() or line[:1] in "+-*":
            parts = line.split()
            if len(parts) >= 2:
                cost = int(parts[1])
                total += cost
                key = (objects.get(ob, "?"), names.get(fn, "?"))
                own[key] = own.get(key, 0) + cost
    # self costs inside the FMUs' objects (called from the master or from
    # each other) are already in `inside` through the master's call edges
    return total, inside, own


def main():
    if len(sys.argv) != 5:
        sys.exit("usage: master_instructions.py SHORT.out STEPS LONG.out STEPS")
    (t1, i1, o1), n1 = profile(sys.argv[1]), int(sys.argv[2])
    (t2, i2, o2), n2 = profile(sys.argv[3]), int(sys.argv[4])
    dn = n2 - n1
    if dn <= 0:
        sys.exit("the second profile must have more macro steps")
    master = ((t2 - i2) - (t1 - i1)) / dn
    print(f"per macro step: {(t2 - t1) / dn:9.0f} instructions in all")
    print(f"                {(i2 - i1) / dn:9.0f} inside the FMUs (fmi2DoStep/GetReal/SetReal, inclusive)")
    print(f"                {master:9.0f} in the master (with the std/libc work it calls)")
    rows = []
    for key in set(o1) | set(o2):
        if "/binaries/" in key[0]:
            continue
        d = (o2.get(key, 0) - o1.get(key, 0)) / dn
        if abs(d) >= 1:
            rows.append((d, key))
    rows.sort(reverse=True)
    print("the master's functions, self instructions per macro step (libm's and libc's")
    print("include the FMUs' calls into them, which the figures above count inside the FMUs):")
    for d, (ob, fn) in rows[:25]:
        print(f"  {d:7.0f}  {fn[:110]}  [{ob.split('/')[-1]}]")


if __name__ == "__main__":
    main()
