"""Reading callgrind's output format for the bench scripts (cg_split.py, cg_glue.py).

Read here instead of through callgrind_annotate, which merges functions of the same name in
different objects: the FMU libraries all instantiate the same generic fmi2-export glue, so
their costs would be added up under one object's name.
"""
import collections
import os
import re


def load(path):
    """Self cost per (object, function) and call edges (caller, callee) -> [calls, inclusive]."""
    names = {"ob": {}, "fn": {}, "fl": {}}
    self_cost = collections.Counter()
    edges = collections.defaultdict(lambda: [0, 0])
    ob = fn = cob = cfn = None
    pending = None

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
                if pending is not None:
                    e = edges[((ob, fn), (cob or ob, cfn))]
                    e[0] += pending
                    e[1] += ir
                    pending = None
                    cob = None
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
                cfn = name("fn", val)
            elif key == "calls":
                pending = int(val.split()[0])
    return self_cost, edges


def inclusive_by_function(self_cost, edges):
    """Inclusive cost per (object, function): its self cost plus its calls' inclusive cost."""
    incl = collections.Counter(self_cost)
    for (caller, _), (_, cost) in edges.items():
        incl[caller] += cost
    return incl
