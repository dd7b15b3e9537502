#!/usr/bin/env bash
# Side-by-side A/B of two builds of the STAAMS search on the generated boards.
#
#   bench/staams/ab.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]
#
# A and B are each a probe binary (a path) or a git revision (built from a temporary
# worktree into `target/ab`; `.` is the working tree as it is). Each run pair starts A and B at the same
# moment with one search worker each (`STAAMS_WORKERS=1`), so that both see the same load:
# on the shared 2-core machines one binary's 10 s run made 1.9 M to 2.8 M moves from one
# run to the next, enough to hide or fake a 10 % difference between sequential runs.
# Defaults: 10 s, 200 tasks, seeds 0-7, boards 1-3. Prints each pair, then per build the
# mean makespan, moves, the gaps (median, max, runs above 5 %), and the paired difference
# B - A with its standard error.
set -euo pipefail
A=${1:?usage: ab.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]}
B=${2:?usage: ab.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]}
SECS=${3:-10}
TASKS=${4:-200}
SEEDS=${5:-"0 1 2 3 4 5 6 7"}
BOARDS=${6:-"1 2 3"}
# (sets `root` and `work`, removed on exit)
# shellcheck source=bench/staams/probe.sh
. "$(dirname "$0")/probe.sh"
probe "$A" a
probe "$B" b

# Where `taskset` is there, A and B run pinned to one core each, swapping cores from one
# pair to the next (the two cores of a shared machine do not run equally fast either).
pin() {
    if command -v taskset > /dev/null && [ "$(nproc)" -ge 2 ]; then
        taskset -c "$1" "${@:2}"
    else
        "${@:2}"
    fi
}
out=$work/pairs
k=0
for s in $SEEDS; do
    for board in $BOARDS; do
        k=$((k + 1))
        i=0
        for x in a b; do
            i=$((i + 1))
            STAAMS_WORKERS=1 STAAMS_SEED=$s pin $(((k + i) % 2)) "$work/$x" "$TASKS" "$board" "$SECS" \
                2>/dev/null | grep '^n=' > "$work/r$x" &
        done
        wait
        line="board $board seed $s"
        for x in a b; do
            if [ ! -s "$work/r$x" ]; then
                echo "ab.sh: build $x printed no result for board $board seed $s" \
                    "($TASKS tasks, $SECS s)" >&2
                exit 1
            fi
            # fields of the probe's line: $3 makespan, $5 lower bound, $15 moves
            line="$line $(awk '{print $3, $5, $15}' "$work/r$x")"
        done
        echo "$line"
        echo "$line" >> "$out"
    done
done

python3 - "$out" <<'PY'
import math, statistics as st, sys
rows = [l.split() for l in open(sys.argv[1])]
a = [(float(r[4]), float(r[5]), int(r[6])) for r in rows]
b = [(float(r[7]), float(r[8]), int(r[9])) for r in rows]
for name, runs in (("A", a), ("B", b)):
    gaps = [100 * (m - lb) / m for m, lb, _ in runs]
    print(f"{name}: {len(runs)} runs, mean makespan {st.mean(m for m, _, _ in runs):.3f} s, "
          f"moves {st.mean(mv for _, _, mv in runs) / 1e6:.2f} M, gap median {st.median(gaps):.2f} % "
          f"max {max(gaps):.2f} %, {sum(g > 5 for g in gaps)} above 5 %")
r = sorted(y[2] / x[2] for x, y in zip(a, b) if x[2] > 0)
if r:
    print(f"moves B / A per pair: median {st.median(r):.3f} (range {r[0]:.2f}-{r[-1]:.2f})")
d = [y[0] - x[0] for x, y in zip(a, b)]
se = st.stdev(d) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
print(f"B - A: mean {st.mean(d):+.3f} s (s.e. {se:.3f}), B better in {sum(x < 0 for x in d)} of {len(d)}")
PY
