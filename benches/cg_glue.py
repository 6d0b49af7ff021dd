#!/usr/bin/env python3
"""Instructions per call of the FMI hot-path functions inside each FMU library, from two
callgrind profiles of runs that differ only in length (the difference cancels loading and
instantiation).

    python3 benches/cg_glue.py SHORT.out LONG.out STEPS

For each FMU library (an object with an `fmi2DoStep`) and each of fmi2SetReal, fmi2GetReal,
fmi2DoStep: calls per step, inclusive instructions per call (the entry point's own and all it
calls, `__tls_get_addr` of the loader included, the host's logger excluded: it is not called
with logging off), and for fmi2DoStep the glue alone, that minus the model's step (the callees
named `<... as fmi2_export::Model>::do_step` or in a model or physics crate, and libm). A model
step the compiler inlined into fmi2DoStep stays in the glue figure (AmbientProfile's). The last
line is the glue of all the listed calls together per communication step.
"""
import sys

from callgrind import load

FUNCTIONS = ("fmi2SetReal", "fmi2GetReal", "fmi2DoStep")
MODEL_CRATES = ("thermoreg", "thermal_plant", "spiking_regulator", "ambient_profile", "peltier_plant")


def inclusive(self_cost, edges, node, seen=()):
    """Self cost of `node` plus the inclusive cost of its calls (callgrind's own figure)."""
    return self_cost.get(node, 0) + sum(v[1] for (a, _), v in edges.items() if a == node)


def is_model(callee):
    ob, fn = callee
    return (
        "libm" in ob
        or "as fmi2_export::Model>::do_step" in fn
        or any(fn.startswith(c + "::") or fn.startswith("<" + c + "::") for c in MODEL_CRATES)
    )


def main():
    a, b, steps = sys.argv[1], sys.argv[2], float(sys.argv[3])
    sa, ea = load(a)
    sb, eb = load(b)
    objects = sorted({ob for (ob, fn) in sb if fn == "fmi2DoStep"})
    print(f"{'FMU library':<24} {'function':<12} {'calls/step':>10} {'per call':>9} {'glue/call':>9}")
    glue_per_step = 0.0
    for ob in objects:
        for fn in FUNCTIONS:
            node = (ob, fn)
            calls = sum(v[0] for (_, c), v in eb.items() if c == node) - sum(
                v[0] for (_, c), v in ea.items() if c == node
            )
            if calls <= 0:
                continue
            incl = inclusive(sb, eb, node) - inclusive(sa, ea, node)
            model = sum(v[1] for (p, c), v in eb.items() if p == node and is_model(c)) - sum(
                v[1] for (p, c), v in ea.items() if p == node and is_model(c)
            )
            glue = f"{(incl - model) / calls:9.1f}" if fn == "fmi2DoStep" else f"{incl / calls:9.1f}"
            glue_per_step += (incl - (model if fn == "fmi2DoStep" else 0)) / steps
            print(f"{ob:<24} {fn:<12} {calls / steps:10.2f} {incl / calls:9.1f} {glue}")
    print(f"{'glue of all these calls, per step':<58} {glue_per_step:9.1f}")


if __name__ == "__main__":
    main()
