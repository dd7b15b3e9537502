"""CP-SAT peer for the STAAMS benchmark (same instances, same time limit).

Reads DIR/board_N.json (written by `staams_scale --export DIR`), solves each with
OR-tools CP-SAT and writes DIR/board_N.cpsat.json: per arm the task sequence with the
chosen stations, CP-SAT's objective and bound, and the time to its first solution.
`staams_scale --import DIR` then times those sequences with the Rust decoder (which adds
travel-vs-dwell and travel-vs-travel clashes) and validates them, side by side.

Model (a documented simplification, in CP-SAT's favour on size):
- one node per (task, arm, option), an option fixing every action's station; only the
  first IK solution of each location is offered, pick slots are all offered;
- per arm an AddCircuit over its option nodes plus a depot (home), arc literals imply
  start_j >= end_i + travel(last station of i, first station of j);
- precedences (all pairs), max gaps (min start of `then` - max end of `first`),
  storage slots used at most once;
- clashes: pairwise NoOverlap of the two arms' action intervals whose stations clash
  while dwelling (travel clashes are left to the decoder).
Times are integers in milliseconds.

Usage: python staams_cpsat.py DIR SECONDS [N ...]
"""

import glob
import itertools
import json
import os
import sys
import time

from ortools.sat.python import cp_model

SCALE = 1000


def ms(x):
    return int(round(x * SCALE))


class FirstSolution(cp_model.CpSolverSolutionCallback):
    def __init__(self, t0):
        super().__init__()
        self.t0 = t0
        self.first = None

    def on_solution_callback(self):
        if self.first is None:
            self.first = time.time() - self.t0


def solve(inst, seconds):
    arms = inst["arms"]
    tasks = inst["tasks"]
    n_arms = len(arms)
    storage = [loc["storage"] is not None for loc in inst["locations"]]
    t0 = time.time()
    m = cp_model.CpModel()
    # Options.
    opts = []  # (task, arm, stations, proc_ms)
    for t, task in enumerate(tasks):
        for a in task["arms"]:
            per_action = []
            for act in task["actions"]:
                cands = act["stations"][a]
                seen, keep = set(), []
                for s in cands:
                    loc = arms[a]["stations"][s]
                    if storage[loc] or loc not in seen:
                        keep.append(s)
                        seen.add(loc)
                per_action.append(keep)
            for chain in itertools.product(*per_action):
                locs = [arms[a]["stations"][s] for s in chain]
                slots = [l for l in locs if storage[l]]
                if len(slots) != len(set(slots)):
                    continue
                proc = sum(act["duration"] for act in task["actions"])
                proc += sum(arms[a]["travel"][x][y] for x, y in zip(chain, chain[1:]))
                opts.append((t, a, list(chain), ms(proc)))
    horizon = 0
    for a in range(n_arms):
        tr = arms[a]["travel"]
        horizon += sum(o[3] + ms(max(tr[o[2][-1]]) if tr else 0) for o in opts if o[1] == a)
    horizon = max(horizon, 1)
    pres = [m.NewBoolVar(f"x{i}") for i in range(len(opts))]
    start = [m.NewIntVar(0, horizon, f"s{i}") for i in range(len(opts))]
    end = [m.NewIntVar(0, horizon, f"e{i}") for i in range(len(opts))]
    ivs = [
        m.NewOptionalIntervalVar(start[i], o[3], end[i], pres[i], f"iv{i}")
        for i, o in enumerate(opts)
    ]
    for t in range(len(tasks)):
        m.AddExactlyOne([pres[i] for i, o in enumerate(opts) if o[0] == t])
    ts = [m.NewIntVar(0, horizon, f"S{t}") for t in range(len(tasks))]
    te = [m.NewIntVar(0, horizon, f"E{t}") for t in range(len(tasks))]
    for i, o in enumerate(opts):
        m.Add(ts[o[0]] == start[i]).OnlyEnforceIf(pres[i])
        m.Add(te[o[0]] == end[i]).OnlyEnforceIf(pres[i])
    makespan = m.NewIntVar(0, horizon, "makespan")
    for a in range(n_arms):
        tr = arms[a]["travel"]
        nodes = [i for i, o in enumerate(opts) if o[1] == a]
        arcs = []
        arm_end = m.NewIntVar(0, horizon, f"end{a}")
        m.Add(makespan >= arm_end)
        empty = m.NewBoolVar(f"empty{a}")
        arcs.append((0, 0, empty))
        for k, i in enumerate(nodes, start=1):
            arcs.append((k, k, pres[i].Not()))
            o = opts[i]
            lit = m.NewBoolVar("")
            arcs.append((0, k, lit))
            m.Add(start[i] >= ms(tr[0][o[2][0]])).OnlyEnforceIf(lit)
            lit = m.NewBoolVar("")
            arcs.append((k, 0, lit))
            m.Add(arm_end >= end[i] + ms(tr[o[2][-1]][0])).OnlyEnforceIf(lit)
            for k2, j in enumerate(nodes, start=1):
                if j == i or opts[j][0] == o[0]:
                    continue
                lit = m.NewBoolVar("")
                arcs.append((k, k2, lit))
                m.Add(start[j] >= end[i] + ms(tr[o[2][-1]][opts[j][2][0]])).OnlyEnforceIf(lit)
        m.AddCircuit(arcs)
    for p in inst["precedences"]:
        for f in p["first"]:
            for t in p["then"]:
                m.Add(ts[t] >= te[f])
        if p["max_gap"] is not None:
            lo = m.NewIntVar(0, horizon, "")
            hi = m.NewIntVar(0, horizon, "")
            m.AddMinEquality(lo, [ts[t] for t in p["then"]])
            m.AddMaxEquality(hi, [te[f] for f in p["first"]])
            m.Add(lo - hi <= ms(p["max_gap"]))
    # Storage slots.
    by_slot = {}
    for i, o in enumerate(opts):
        for s in o[2]:
            loc = arms[o[1]]["stations"][s]
            if storage[loc]:
                by_slot.setdefault(loc, []).append(i)
    for lits in by_slot.values():
        m.AddAtMostOne([pres[i] for i in lits])
    # Dwell clashes.
    if n_arms == 2:
        clash = set(map(tuple, inst["dwell_clash"]))
        a0 = [i for i, o in enumerate(opts) if o[1] == 0]
        a1 = [i for i, o in enumerate(opts) if o[1] == 1]
        for i in a0:
            for j in a1:
                if opts[i][0] == opts[j][0]:
                    continue
                if any((x, y) in clash for x in opts[i][2] for y in opts[j][2]):
                    m.AddNoOverlap([ivs[i], ivs[j]])
    m.Minimize(makespan)
    solver = cp_model.CpSolver()
    # The solver gets the full limit; building the model is reported separately.
    solver.parameters.max_time_in_seconds = seconds
    solver.parameters.num_workers = 1
    cb = FirstSolution(t0)
    status = solver.Solve(m, cb)
    out = {
        "status": solver.StatusName(status),
        "model_seconds": time.time() - t0 - solver.WallTime(),  # building the model
        "seconds": time.time() - t0,
        "first_feasible": cb.first,
        "objective": None,
        "bound": solver.BestObjectiveBound() / SCALE,
        "arms": [[] for _ in range(n_arms)],
    }
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        out["objective"] = solver.ObjectiveValue() / SCALE
        chosen = [i for i in range(len(opts)) if solver.Value(pres[i])]
        chosen.sort(key=lambda i: solver.Value(start[i]))
        for i in chosen:
            t, a, chain, _ = opts[i]
            out["arms"][a].append({"task": t, "stations": chain})
    return out


def main():
    d = sys.argv[1]
    seconds = float(sys.argv[2])
    sizes = set(int(x) for x in sys.argv[3:])
    for path in sorted(glob.glob(os.path.join(d, "board_*.json"))):
        if path.endswith(".cpsat.json"):
            continue
        n = int(os.path.basename(path)[6:-5])
        if sizes and n not in sizes:
            continue
        with open(path) as f:
            inst = json.load(f)
        res = solve(inst, seconds)
        with open(path[:-5] + ".cpsat.json", "w") as f:
            json.dump(res, f)
        print(n, res["status"], res["objective"], res["bound"], res["first_feasible"], flush=True)


if __name__ == "__main__":
    main()
