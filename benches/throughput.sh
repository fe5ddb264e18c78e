#!/bin/bash
# Evolution throughput: control steps per second of a BARN training run (examples/barn.toml),
# read from each run's own stats.csv (its last row's steps and wall_seconds), two binaries
# interleaved on 2 threads (old, new, old, new), then the new one on 1 thread, whose statistics
# and best.tree must equal the 2-thread run's. Not part of cargo test.
#   benches/throughput.sh OLD_GPC NEW_GPC [GENERATIONS (default 20)] [WORK_DIR]
set -eu
OLD=$1
NEW=$2
G=${3:-20}
W=${4:-$(mktemp -d)}
CFG=$(cd "$(dirname "$0")/.." && pwd)/examples/barn.toml
rate() {
    tail -1 "$1/stats.csv" | awk -F, '{printf "%d steps / %.1f s = %.0f steps/s\n", $12, $13, $12 / $13}'
}
for i in 1 2; do
    for who in old new; do
        bin=$OLD
        [ $who = new ] && bin=$NEW
        d=$W/$who-t2-$i
        rm -rf "$d"
        "$bin" evolve --config "$CFG" --generations "$G" --out "$d" --threads 2 -q
        echo "$who, 2 threads, run $i: $(rate "$d")"
    done
done
d=$W/new-t1
rm -rf "$d"
"$NEW" evolve --config "$CFG" --generations "$G" --out "$d" --threads 1 -q
echo "new, 1 thread: $(rate "$d")"
# The columns before wall_seconds: everything but the timing (and gamma, after it).
if cmp -s <(cut -d, -f1-12 "$d/stats.csv") <(cut -d, -f1-12 "$W/new-t2-1/stats.csv") &&
    cmp -s "$d/best.tree" "$W/new-t2-1/best.tree"; then
    echo "new: 1 and 2 threads give the same statistics and best.tree"
else
    echo "new: 1 and 2 threads DIFFER"
    exit 1
fi
