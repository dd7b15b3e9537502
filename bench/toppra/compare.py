"""Runs toppra on the Duet time-scaling benchmark paths and compares with Duet's numbers.

Input: the JSON written by
    cargo run --release -p duet-planner --example export_timescale_paths -- bench/toppra/paths.json
which holds each path's exact pieces (lines and circular blends), the iiwa 14 limits and
Duet's time_optimal durations and median solve times (plus its forward-backward check, "fb"). toppra gets the *same* geometry (the
class below evaluates those pieces) and a uniform grid with the same number of intervals.

Usage: .venv/bin/python compare.py paths.json
"""

import json
import sys
import time

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

ta.setup_logging("WARNING")


class PiecewisePath(ta.interpolator.AbstractGeometricPath):
    """Duet's blended path: lines and circular arcs, parametrised by arc length."""

    def __init__(self, spans, length):
        self.spans = spans
        self.s0 = np.array([sp["s0"] for sp in spans])
        self.length = length
        p = spans[0]["piece"]
        self._dof = len(p["start"] if p["kind"] == "line" else p["centre"])
        for sp in spans:
            pc = sp["piece"]
            for k in ("start", "dir", "centre", "x", "y"):
                if k in pc:
                    pc[k] = np.array(pc[k])

    @property
    def dof(self):
        return self._dof

    @property
    def path_interval(self):
        return np.array([0.0, self.length])

    def _one(self, s, order):
        i = max(0, min(len(self.spans) - 1, np.searchsorted(self.s0, s, side="right") - 1))
        sp = self.spans[i]
        u = min(max(s - sp["s0"], 0.0), sp["len"])
        pc = sp["piece"]
        if pc["kind"] == "line":
            if order == 0:
                return pc["start"] + u * pc["dir"]
            return pc["dir"] if order == 1 else np.zeros(self._dof)
        r = pc["r"]
        c, sn = np.cos(u / r), np.sin(u / r)
        radial = pc["x"] * c + pc["y"] * sn
        if order == 0:
            return pc["centre"] + r * radial
        if order == 1:
            return -pc["x"] * sn + pc["y"] * c
        return -radial / r

    def __call__(self, ss, order=0):
        if np.isscalar(ss):
            return self._one(float(ss), order)
        ss = np.asarray(ss, dtype=float)
        idx = np.clip(np.searchsorted(self.s0, ss, side="right") - 1, 0, len(self.spans) - 1)
        out = np.empty((ss.shape[0], self._dof))
        for i in np.unique(idx):
            m = idx == i
            sp = self.spans[i]
            u = np.clip(ss[m] - sp["s0"], 0.0, sp["len"])[:, None]
            pc = sp["piece"]
            if pc["kind"] == "line":
                vals = [pc["start"] + u * pc["dir"], np.broadcast_to(pc["dir"], (u.shape[0], self._dof)),
                        np.zeros((u.shape[0], self._dof))]
                out[m] = vals[order]
                continue
            r = pc["r"]
            c, sn = np.cos(u / r), np.sin(u / r)
            radial = pc["x"] * c + pc["y"] * sn
            vals = [pc["centre"] + r * radial, -pc["x"] * sn + pc["y"] * c, -radial / r]
            out[m] = vals[order]
        return out


def duration(grid, sd):
    return float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))


def main():
    data = json.load(open(sys.argv[1]))
    print(f"{'path':<11} {'grid':>5} {'duet s':>10} {'toppra s':>10} {'diff %':>8} "
          f"{'duet ms':>8} {'toppra ms':>9} {'duet pts':>8} {'fb s':>10} {'fb ms':>7}")
    for p in data:
        path = PiecewisePath(p["spans"], p["length"])
        vmax, amax = np.array(p["vmax"]), np.array(p["amax"])
        vel = constraint.JointVelocityConstraint(np.vstack([-vmax, vmax]).T)
        acc = constraint.JointAccelerationConstraint(np.vstack([-amax, amax]).T)
        for d in p["duet"]:
            n = d["grid_points"]
            grid = np.linspace(0.0, p["length"], n + 1)
            times, dur = [], None
            for _ in range(11):
                inst = algo.TOPPRA([vel, acc], path, gridpoints=grid)
                t0 = time.perf_counter()
                inst.compute_parameterization(0.0, 0.0)
                times.append((time.perf_counter() - t0) * 1e3)
                data_ = inst.problem_data
                if data_.sd_vec is None:
                    break
                dur = duration(data_.gridpoints, data_.sd_vec)
            ms = float(np.median(times))
            diff = (d["duration"] - dur) / dur * 100 if dur else float("nan")
            print(f"{p['name']:<11} {n:>5} {d['duration']:>10.5f} {dur:>10.5f} {diff:>+8.3f} "
                  f"{d['median_solve_ms']:>8.2f} {ms:>9.2f} {d['actual_points']:>8} "
                  f"{d['reachability_duration']:>10.5f} {d['median_reachability_ms']:>7.2f}")


if __name__ == "__main__":
    main()
