#!/usr/bin/env python3
"""Instructions per step by function, from two callgrind profiles of runs that differ only in
length: (cost in the long run - cost in the short run) / (difference in steps), so loading,
unzipping and instantiation cancel out.

    python3 benches/cg_split.py SHORT.out LONG.out STEPS [--inclusive] [--min N]

The profiles are read by callgrind.py (why not callgrind_annotate: there).
"""
import os
import sys

import callgrind


def load(path):
    """Self and inclusive cost per (object, function)."""
    self_cost, edges = callgrind.load(path)
    return self_cost, callgrind.inclusive_by_function(self_cost, edges)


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
