#!/usr/bin/env python3
"""Instructions per step by function, from two callgrind profiles of runs that differ only in
length: (cost in the long run - cost in the short run) / (difference in steps), so loading,
unzipping and instantiation cancel out.

    python3 benches/cg_split.py SHORT.out LONG.out STEPS [--inclusive] [--min N]

Reads the callgrind format itself instead of calling callgrind_annotate, which merges
functions of the same name in different objects (the FMU libraries all instantiate the same
generic fmi2-export glue, so their costs would be added up under one object's name).
"""
import collections
import os
import re
import sys


def load(path):
    """Self and inclusive cost per (object, function)."""
    names = {"ob": {}, "fn": {}, "fl": {}}
    self_cost = collections.Counter()
    incl_calls = collections.Counter()
    ob = fn = cob = None
    pending_call = False
    # Compressed names: "(id) name" defines, "(id)" refers.
    def name(kind, text):
        m = re.match(r"\((\d+)\)(?: (.*))?$", text)
        if not m:
            return text
        if m.group(2) is not None:
            names[kind][m.group(1)] = m.group(2)
        return names[kind].get(m.group(1), text)
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line:
                continue
            c = line[0]
            if c.isdigit() or c in "+-*":
                parts = line.split()
                if len(parts) < 2:
                    continue
                ir = int(parts[1])
                if pending_call:
                    incl_calls[(ob, fn)] += ir
                    pending_call = False
                else:
                    self_cost[(ob, fn)] += ir
                continue
            key, _, val = line.partition("=")
            if key == "ob":
                # By file name: each run unzips the FMUs into a fresh temporary directory.
                ob = os.path.basename(name("ob", val))
                cob = None
            elif key == "fn":
                fn = name("fn", val)
            elif key in ("fl", "fi", "fe", "cfi", "cfl"):
                name("fl", val)
            elif key == "cob":
                cob = os.path.basename(name("ob", val))
            elif key == "cfn":
                name("fn", val)
            elif key == "calls":
                pending_call = True
    incl = collections.Counter(self_cost)
    for k, v in incl_calls.items():
        incl[k] += v
    return self_cost, incl


def short(obj):
    base = os.path.basename(obj or "?")
    return base


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    inclusive = "--inclusive" in sys.argv
    minimum = 2.0
    if "--min" in sys.argv:
        minimum = float(sys.argv[sys.argv.index("--min") + 1])
        args.remove(sys.argv[sys.argv.index("--min") + 1])
    a, b, steps = args[0], args[1], float(args[2])
    sa, ia = load(a)
    sb, ib = load(b)
    da, db = (ia, ib) if inclusive else (sa, sb)
    rows = []
    for k in set(da) | set(db):
        v = (db.get(k, 0) - da.get(k, 0)) / steps
        if abs(v) >= minimum:
            rows.append((v, k))
    rows.sort(reverse=True)
    total = (sum(sb.values()) - sum(sa.values())) / steps
    print(f"{total:9.1f}  TOTAL per step ({'inclusive' if inclusive else 'self'} cost by function below)")
    for v, (ob, fn) in rows:
        print(f"{v:9.1f}  {fn[:150]}  [{short(ob)}]")


if __name__ == "__main__":
    main()
