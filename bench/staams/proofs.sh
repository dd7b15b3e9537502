#!/usr/bin/env bash
# The 1 s goal of issue 6 (proven optimal up to 20 OVCs), side by side for two builds.
#
#   bench/staams/proofs.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]
#
# A and B as in ab.sh: a probe binary (a path) or a git revision (`.`: the working tree).
# Each board, seed and size is solved by A and then by B, one after the other, with the
# solver's default two workers (the goal is about the solver as it ships, and the two
# builds then see the same machine within a second of each other). Defaults: 1 s, 12 14
# 16 18 20 tasks, seeds 0-1, boards 0-7: the table of the README's goals line. Prints each
# run whose proof or plan differs between the builds, then per build and size the mean
# makespan, mean bound, proofs and mean nodes.
set -euo pipefail
A=${1:?usage: proofs.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]}
B=${2:?usage: proofs.sh A B [SECONDS] [TASKS] [SEEDS] [BOARDS]}
SECS=${3:-1}
TASKS=${4:-"12 14 16 18 20"}
SEEDS=${5:-"0 1"}
BOARDS=${6:-"0 1 2 3 4 5 6 7"}
# (sets `root` and `work`, removed on exit)
# shellcheck source=bench/staams/probe.sh
. "$(dirname "$0")/probe.sh"
probe "$A" a
probe "$B" b

out=$work/runs
for n in $TASKS; do
    for board in $BOARDS; do
        for s in $SEEDS; do
            line="$n $board $s"
            for x in a b; do
                r=$(STAAMS_SEED=$s "$work/$x" "$n" "$board" "$SECS" 2>/dev/null | grep '^n=' || true)
                if [ -z "$r" ]; then
                    echo "proofs.sh: build $x printed no result for $n tasks, board $board," \
                        "seed $s ($SECS s)" >&2
                    exit 1
                fi
                # fields of the probe's line: $3 makespan, $5 lower bound, $9 optimal,
                # $13 nodes, $19 solve time
                line="$line $(echo "$r" | awk '{print $3, $5, $9, $13, $19}')"
            done
            echo "$line" >> "$out"
        done
    done
done

python3 - "$out" <<'PY'
import collections, statistics as st, sys
rows = [l.split() for l in open(sys.argv[1])]
print("tasks board seed | A: makespan bound proven nodes time | B: the same")
for r in rows:
    if r[3] != r[8] or r[5] != r[10]:
        print(" ".join(r[:3]), "|", " ".join(r[3:8]), "|", " ".join(r[8:13]))
by = collections.defaultdict(list)
for r in rows:
    by[int(r[0])].append(r)
print("tasks | A: mean makespan / mean bound / proofs / mean nodes | B: the same")
for n in sorted(by):
    cells = []
    for k in (3, 8):
        runs = by[n]
        cells.append(
            f"{st.mean(float(r[k]) for r in runs):.3f} / {st.mean(float(r[k + 1]) for r in runs):.3f}"
            f" / {sum(r[k + 2] == 'true' for r in runs)} of {len(runs)}"
            f" / {st.mean(int(r[k + 3]) for r in runs):.0f}"
        )
    print(f"{n} | {cells[0]} | {cells[1]}")
PY
