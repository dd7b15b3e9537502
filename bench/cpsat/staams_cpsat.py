"""CP-SAT peer for the STAAMS benchmark (same instances, same time limit).

Reads DIR/board_N.json (written by `staams_scale --export DIR`), solves each with
OR-tools CP-SAT and writes DIR/board_N.cpsat.json: CP-SAT's status, objective and bound,
the time to its first solution, and its plan: per arm the task sequence with the chosen
stations, and the timeline as CP-SAT timed it (every dwell and travel, in seconds).
`staams_scale --cpsat DIR` then checks that timeline with the Rust validator, times the
sequences with the Rust decoder, and prints both beside the Rust solver's result.

Model (session 36; the first one had a circuit node per (task, arm, stations) option, so
its arcs grew with the square of the pick slots: no solution at 25 tasks and up in 10 s,
and 144 s of model building at 200 tasks):
- per arm one node per task it can do (presence literal), one AddCircuit over them plus
  a depot (home); every candidate station of an action (both IK solutions, every storage
  slot) is offered as a choice literal;
- each action has a start, an end (start + duration) and a departure (no sooner than its
  end: the arm waits at the station it is at, as the Rust decoder's arms do); the next
  action starts at the departure plus the travel between the two chosen stations (one
  constraint per pair of choices, enforced by the arc's and the choices' literals);
- each arm leaves home at a time of its own and is back home at its end; the makespan is
  the later end;
- precedences (all pairs), max gaps (min start of `then` - max end of `first`), storage
  slots used at most once;
- clashes: every dwell (working or waiting, home too) is an optional interval per station
  choice; where the export has the travel clashes (`travel_dwell`, `travel_travel`, up to
  `staams_scale`'s `FULL_UP_TO` tasks) every travel is one too, per pair of choices. Per
  occupancy of arm 0, one NoOverlap holds its intervals and those of every occupancy of
  arm 1 it clashes with (exact: one arm's own intervals never overlap). Without the
  travel clashes the plan is CP-SAT's for the dwell clashes only, and the decoder adds
  the rest;
- two workers, as the Rust solver has; no probing in presolve (it took 9.2 of 10 s at
  100 tasks, and no plan was found).
Times are integers in milliseconds: travels rounded up and `max_gap`s down, so CP-SAT's
timeline holds in seconds too. Where the travel clashes are in, CP-SAT's bound holds for
its model: plans that wait only where they are (no detour home to let the other arm
pass, which the decoder may make).

With `--hint`, CP-SAT starts from DIR/board_N.hint.json, Duet's first plan (the best of
its greedy constructions, before any search: its arms, orders and stations), and the
answers go to board_N.cpsat-hint.json.

Usage: python staams_cpsat.py [--hint] DIR SECONDS [N ...]
"""

import glob
import json
import math
import os
import sys
import time

from ortools.sat.python import cp_model

SCALE = 1000
WORKERS = 2


def ms(x):
    return int(round(x * SCALE))


def ms_up(x):
    """A travel in milliseconds, rounded up, and a `max_gap`, rounded down (`ms_down`):
    CP-SAT's timeline then holds in seconds."""
    return math.ceil(x * SCALE - 1e-9)


def ms_down(x):
    return math.floor(x * SCALE + 1e-9)


class FirstSolution(cp_model.CpSolverSolutionCallback):
    def __init__(self, t0):
        super().__init__()
        self.t0 = t0
        self.first = None

    def on_solution_callback(self):
        if self.first is None:
            self.first = time.time() - self.t0


class Model:
    """The CP-SAT model of one exported instance (see the module doc)."""

    def __init__(self, inst):
        self.inst = inst
        self.m = cp_model.CpModel()
        arms, tasks = inst["arms"], inst["tasks"]
        self.travels = "travel_dwell" in inst
        longest = max(max(max(row) for row in a["travel"]) for a in arms)
        # An upper bound on any sensible plan: one arm doing everything, the longest hops.
        h = ms(sum(sum(act["duration"] for act in t["actions"]) for t in tasks))
        self.horizon = h + ms_up(longest) * (2 * len(tasks) + 2)
        # occ[a][key]: arm a's intervals at occupancy key, ("D", s) or ("T", f, g).
        self.occ = [dict() for _ in arms]
        self.node = {}
        self.arc_lit = {}
        self.detour = {}
        self.makespan = self.var("makespan")
        for t in range(len(tasks)):
            for a in tasks[t]["arms"]:
                self.node[(t, a)] = self.task_on(t, a)
        self.ts, self.te = [], []
        for t, task in enumerate(tasks):
            self.ts.append(self.var(f"S{t}"))
            self.te.append(self.var(f"E{t}"))
            self.m.AddExactlyOne([self.node[(t, a)]["x"] for a in task["arms"]])
            for a in task["arms"]:
                nd = self.node[(t, a)]
                self.m.Add(self.ts[t] == nd["acts"][0]["start"]).OnlyEnforceIf(nd["x"])
                self.m.Add(self.te[t] == nd["acts"][-1]["end"]).OnlyEnforceIf(nd["x"])
        self.home = [self.arm_route(a) for a in range(len(arms))]
        self.constraints()
        if len(arms) == 2:
            self.clashes()
        self.m.Minimize(self.makespan)

    def var(self, name=""):
        return self.m.NewIntVar(0, self.horizon, name)

    def both(self, lits):
        """A literal equal to the conjunction of `lits` (`None`s left out)."""
        uniq = []
        for lit in lits:
            if lit is not None and all(lit is not u for u in uniq):
                uniq.append(lit)
        if len(uniq) == 1:
            return uniq[0]
        b = self.m.NewBoolVar("")
        self.m.AddBoolAnd(uniq).OnlyEnforceIf(b)
        self.m.AddBoolOr([u.Not() for u in uniq] + [b])
        return b

    def dwell(self, a, s, start, end, lit):
        size = self.var()
        self.m.Add(start + size == end)
        iv = (
            self.m.NewIntervalVar(start, size, end, "")
            if lit is None
            else self.m.NewOptionalIntervalVar(start, size, end, lit, "")
        )
        self.occ[a].setdefault(("D", s), []).append(iv)

    def hop(self, a, p, q, when):
        """`q` starts when `p` departs plus the travel between their chosen stations, where
        `when` holds: per pair of choices one constraint (and, with the travel clashes,
        one interval)."""
        tr = self.inst["arms"][a]["travel"]
        for f, lf in zip(p["stations"], p["lits"]):
            for g, lg in zip(q["stations"], q["lits"]):
                d = ms_up(tr[f][g])
                if self.travels:
                    b = self.both([when, lf, lg])
                    self.m.Add(q["start"] == p["depart"] + d).OnlyEnforceIf(b)
                    iv = self.m.NewOptionalIntervalVar(p["depart"], d, q["start"], b, "")
                    self.occ[a].setdefault(("T", f, g), []).append(iv)
                else:
                    lits = [when]
                    for lit in (lf, lg):
                        if lit is not None and all(lit is not w for w in lits):
                            lits.append(lit)
                    self.m.Add(q["start"] == p["depart"] + d).OnlyEnforceIf(lits)

    def hop_or_detour(self, a, p, q, when):
        """[`hop`], or (with the travel clashes) by way of home, waiting there: the Rust
        decoder sends an arm home where it stands in the other's way. Returns the detour's
        literal and times (`None` without the travel clashes)."""
        if not self.travels:
            self.hop(a, p, q, when)
            return None
        m = self.m
        direct, via = m.NewBoolVar(""), m.NewBoolVar("")
        m.Add(direct + via == when)
        self.hop(a, p, q, direct)
        arrive, leave = self.var(), self.var()
        home_in = {"stations": [0], "lits": [None], "start": arrive}
        home_out = {"stations": [0], "lits": [None], "depart": leave}
        self.hop(a, p, home_in, via)
        self.dwell(a, 0, arrive, leave, via)
        self.hop(a, home_out, q, via)
        return (via, arrive, leave)

    def task_on(self, t, a):
        """Task t on arm a: its presence, and per action its station choices and times."""
        m = self.m
        x = m.NewBoolVar(f"x{t}_{a}")
        acts = []
        for k, act in enumerate(self.inst["tasks"][t]["actions"]):
            sts = act["stations"][a]
            if len(sts) == 1:
                lits = [x]
            else:
                lits = [m.NewBoolVar(f"y{t}_{a}_{k}_{s}") for s in sts]
                m.Add(sum(lits) == 1).OnlyEnforceIf(x)
                m.Add(sum(lits) == 0).OnlyEnforceIf(x.Not())
            start, end, depart = self.var(), self.var(), self.var()
            dur = ms(act["duration"])
            m.Add(end == start + dur).OnlyEnforceIf(x)
            m.Add(depart >= end).OnlyEnforceIf(x)
            here = {"stations": sts, "lits": lits, "start": start, "end": end}
            here.update(depart=depart, dur=dur)
            for s, lit in zip(sts, lits):
                self.dwell(a, s, start, depart, lit)
            if acts:
                self.hop(a, acts[-1], here, x)
            acts.append(here)
        return {"x": x, "acts": acts}

    def arm_route(self, a):
        """Arm a's circuit from home through its tasks and back, its home dwells, its end."""
        m = self.m
        leave, back = self.var(f"leave{a}"), self.var(f"back{a}")
        m.Add(self.makespan >= back)
        home = {"stations": [0], "lits": [None], "depart": leave, "start": back}
        self.dwell(a, 0, 0, leave, None)
        self.dwell(a, 0, back, self.makespan, None)
        empty = m.NewBoolVar(f"empty{a}")
        m.Add(leave == 0).OnlyEnforceIf(empty)
        m.Add(back == 0).OnlyEnforceIf(empty)
        arcs = [(0, 0, empty)]
        self.arc_lit[(a, None, None)] = empty
        mine = [t for t in range(len(self.inst["tasks"])) if (t, a) in self.node]
        for k, t in enumerate(mine, start=1):
            nd = self.node[(t, a)]
            first, last = nd["acts"][0], nd["acts"][-1]
            arcs.append((k, k, nd["x"].Not()))
            lit = m.NewBoolVar("")
            arcs.append((0, k, lit))
            self.arc_lit[(a, None, t)] = lit
            self.hop(a, home, first, lit)
            lit = m.NewBoolVar("")
            arcs.append((k, 0, lit))
            self.arc_lit[(a, t, None)] = lit
            self.hop(a, last, home, lit)
            for k2, t2 in enumerate(mine, start=1):
                if t2 != t:
                    lit = m.NewBoolVar("")
                    arcs.append((k, k2, lit))
                    self.arc_lit[(a, t, t2)] = lit
                    self.detour[(a, t, t2)] = self.hop_or_detour(
                        a, last, self.node[(t2, a)]["acts"][0], lit
                    )
        m.AddCircuit(arcs)
        # Redundant, for the bound: the arm's end is no sooner than its tasks' work, each
        # with its least way in (from home or any other task's last station) and through.
        tr = self.inst["arms"][a]["travel"]
        work = []
        for t in mine:
            acts = self.node[(t, a)]["acts"]
            way = sum(act["dur"] for act in acts)
            way += sum(
                min(ms_up(tr[f][g]) for f in p["stations"] for g in q["stations"])
                for p, q in zip(acts, acts[1:])
            )
            ends = [0] + [
                f for t2 in mine if t2 != t for f in self.node[(t2, a)]["acts"][-1]["stations"]
            ]
            way += min(ms_up(tr[f][g]) for f in ends for g in acts[0]["stations"])
            work.append(way * self.node[(t, a)]["x"])
        if mine:
            m.Add(back >= sum(work))
        return {"leave": leave, "back": back}

    def constraints(self):
        m, inst = self.m, self.inst
        for p in inst["precedences"]:
            for f in p["first"]:
                for t in p["then"]:
                    m.Add(self.ts[t] >= self.te[f])
            if p["max_gap"] is not None:
                lo, hi = self.var(), self.var()
                m.AddMinEquality(lo, [self.ts[t] for t in p["then"]])
                m.AddMaxEquality(hi, [self.te[f] for f in p["first"]])
                m.Add(lo - hi <= ms_down(p["max_gap"]))
        by_slot = {}
        for (t, a), nd in self.node.items():
            for act in nd["acts"]:
                for s, lit in zip(act["stations"], act["lits"]):
                    loc = inst["arms"][a]["stations"][s]
                    if loc is not None and inst["locations"][loc]["storage"] is not None:
                        by_slot.setdefault(loc, []).append(lit)
        for lits in by_slot.values():
            m.AddAtMostOne(lits)

    def clashes(self):
        """Per occupancy of arm 0, one NoOverlap with every clashing occupancy of arm 1."""
        near = {}
        for s0, s1 in self.inst["dwell_clash"]:
            near.setdefault(("D", s0), []).append(("D", s1))
        for arm, f, g, s in self.inst.get("travel_dwell", []):
            if arm == 0:
                near.setdefault(("T", f, g), []).append(("D", s))
            else:
                near.setdefault(("D", s), []).append(("T", f, g))
        for f0, g0, f1, g1 in self.inst.get("travel_travel", []):
            near.setdefault(("T", f0, g0), []).append(("T", f1, g1))
        for k0, k1s in sorted(near.items()):
            mine = self.occ[0].get(k0, [])
            theirs = [iv for k1 in k1s for iv in self.occ[1].get(k1, [])]
            if mine and theirs:
                self.m.AddNoOverlap(mine + theirs)

    def add_hint(self, hint):
        """Hints `hint` (Duet's first plan): the arms' tasks, orders and stations. Its times
        are not hinted: they are the decoder's, in seconds, and CP-SAT's rounded travels
        would not meet them exactly."""
        on = set()
        chosen = {}
        for a, seq in enumerate(hint["arms"]):
            order = [v["task"] for v in seq]
            for f, t in zip([None] + order, order + [None]):
                on.add((a, f, t))
            if not order:
                on.add((a, None, None))
            for v in seq:
                chosen[(v["task"], a)] = v["stations"]
        for (t, a), nd in self.node.items():
            self.m.AddHint(nd["x"], (t, a) in chosen)
            for act, st in zip(nd["acts"], chosen.get((t, a), [None] * len(nd["acts"]))):
                if act["lits"][0] is not nd["x"]:
                    for s, lit in zip(act["stations"], act["lits"]):
                        self.m.AddHint(lit, s == st)
        for key, lit in self.arc_lit.items():
            self.m.AddHint(lit, key in on)

    def answer(self, solver):
        """Per arm the visits (task, stations) and the timeline, in seconds."""
        val = solver.Value
        out_arms, timelines, entries = [], [], []
        for a in range(len(self.inst["arms"])):
            mine = [(t, nd) for (t, b), nd in self.node.items() if b == a and val(nd["x"])]
            mine.sort(key=lambda tn: val(tn[1]["acts"][0]["start"]))
            visits, line = [], []
            leave, back = val(self.home[a]["leave"]), val(self.home[a]["back"])
            line.append(["dwell", 0, 0, leave])
            at, now, prev = 0, leave, None
            for t, nd in mine:
                stations = []
                via = self.detour.get((a, prev, t)) if prev is not None else None
                if via is not None and val(via[0]):
                    line.append(["travel", at, 0, now, val(via[1])])
                    line.append(["dwell", 0, val(via[1]), val(via[2])])
                    at, now = 0, val(via[2])
                for k, act in enumerate(nd["acts"]):
                    s = next(s for s, lit in zip(act["stations"], act["lits"]) if val(lit))
                    stations.append(s)
                    entries.append(
                        {"task": t, "action": k, "arm": a, "station": s}
                        | {"start": val(act["start"]) / SCALE, "end": val(act["end"]) / SCALE}
                    )
                    line.append(["travel", at, s, now, val(act["start"])])
                    line.append(["dwell", s, val(act["start"]), val(act["depart"])])
                    at, now = s, val(act["depart"])
                visits.append({"task": t, "stations": stations})
                prev = t
            if mine:
                line.append(["travel", at, 0, now, back])
                line.append(["dwell", 0, back, val(self.makespan)])
            else:
                line = [["dwell", 0, 0, val(self.makespan)]]
            out_arms.append(visits)
            timelines.append(
                [[x[0], *x[1:-2], x[-2] / SCALE, x[-1] / SCALE] for x in line]
            )
        return out_arms, timelines, entries


def complete_hint(model, seconds):
    """Completes the hint of `model` (its decisions) with times: CP-SAT solves the model
    with the hinted decisions fixed, and its answer becomes the hint of every variable
    (with every clash modelled, CP-SAT did not complete the decisions alone within 30 s
    at 10 tasks). Its time counts as CP-SAT's: the search gets what is left."""
    fixed = cp_model.CpSolver()
    fixed.parameters.fix_variables_to_their_hinted_value = True
    fixed.parameters.max_time_in_seconds = seconds
    fixed.parameters.num_workers = WORKERS
    status = fixed.Solve(model.m)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return
    proto = model.m.Proto()
    model.m.ClearHints()
    for i in range(len(proto.variables)):
        model.m.proto.solution_hint.vars.append(i)
        model.m.proto.solution_hint.values.append(fixed.Value(model.m.GetIntVarFromProtoIndex(i)))


def solve(inst, seconds, hint=None):
    t0 = time.time()
    model = Model(inst)
    built = time.time()
    if hint is not None:
        model.add_hint(hint)
        complete_hint(model, seconds)
    solver = cp_model.CpSolver()
    # The solver gets the full limit; building the model is reported separately.
    solver.parameters.max_time_in_seconds = max(seconds - (time.time() - built), 0.01)
    solver.parameters.num_workers = WORKERS
    solver.parameters.random_seed = 0
    solver.parameters.cp_model_probing_level = 0
    cb = FirstSolution(built)
    status = solver.Solve(model.m, cb)
    out = {
        "status": solver.StatusName(status),
        "travel_clashes": model.travels,
        "model_seconds": built - t0,
        "seconds": time.time() - built,
        "first_feasible": cb.first,
        "objective": None,
        "bound": solver.BestObjectiveBound() / SCALE,
        "arms": [[] for _ in inst["arms"]],
        "timelines": None,
        "entries": None,
    }
    if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        out["objective"] = solver.ObjectiveValue() / SCALE
        out["arms"], out["timelines"], out["entries"] = model.answer(solver)
    return out


def main():
    args = sys.argv[1:]
    hinted = "--hint" in args
    args = [a for a in args if a != "--hint"]
    d = args[0]
    seconds = float(args[1])
    sizes = set(int(x) for x in args[2:])
    for path in sorted(glob.glob(os.path.join(d, "board_*.json"))):
        name = os.path.basename(path)[6:-5]
        if not name.isdigit() or (sizes and int(name) not in sizes):
            continue
        with open(path) as f:
            inst = json.load(f)
        hint = None
        if hinted:
            with open(path[:-5] + ".hint.json") as f:
                hint = json.load(f)
        res = solve(inst, seconds, hint)
        with open(path[:-5] + (".cpsat-hint.json" if hinted else ".cpsat.json"), "w") as f:
            json.dump(res, f)
        print(
            name,
            res["status"],
            res["objective"],
            res["bound"],
            res["first_feasible"],
            "model %.1f s" % res["model_seconds"],
            flush=True,
        )


if __name__ == "__main__":
    main()
