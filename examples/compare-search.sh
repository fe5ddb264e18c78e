#!/usr/bin/env bash
# Search methods at equal budgets on the same seeds: one experiment run once per method and
# seed, the methods differing only in the tables they give (population, generations and maps
# per generation stay the experiment's, so every method gets the same episodes per
# generation). Prints a table of each run's validation and test success from its bench.json
# (the run's own final choice on validation), the trees it simulated, its final generation's
# mean tree size, the control steps simulated (the evaluation time, independent of the
# machine's load) and its wall time, then the median over seeds per method.
# Usage: examples/compare-search.sh CONFIG OUT_DIR "SEEDS" NAME=TABLES...
#   TABLES is TOML of whole tables, each replacing the experiment's table of that name (or
#   added): $'[selection]\nkind = "tournament"\nsize = 3', or with two tables
#   $'[selection]\nkind = "lexicase"\n[constant_mutation]\nsigma = 0.1'; lines before its
#   first table are top-level keys that replace the experiment's: $'duplicates = "semantic"'.
# Example: examples/compare-search.sh examples/free-nav.toml runs/cmp "1 2 3 4 5" \
#   $'tournament=[selection]\nkind = "tournament"\nsize = 3' \
#   $'lexicase=[selection]\nkind = "lexicase"'
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cfg=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
out=$2
seeds=$3
shift 3
gpc=${GPC:-$root/target/release/gpc}
[ -x "$gpc" ] || (cd "$root" && cargo build --release)
mkdir -p "$out"
names=()
for m in "$@"; do
    name=${m%%=*}
    table=${m#*=}
    names+=("$name")
    # The experiment with its relative paths made absolute, the top-level keys TABLES sets
    # before its first table put in place of the experiment's, and the tables TABLES names
    # replaced by TABLES's.
    heads=$(printf '%s\n' "$table" | grep '^\[' | tr '\n' '|' || true)
    awk -v dir="$(dirname "$cfg")" -v table="$table" -v heads="|$heads" '
        BEGIN {
            n = split(table, lines, "\n"); top = ""; rest = ""; intable = 0
            for (i = 1; i <= n; i++) {
                if (lines[i] ~ /^\[/) intable = 1
                if (intable) rest = rest lines[i] "\n"
                else if (lines[i] != "") {
                    top = top lines[i] "\n"; k = lines[i]; sub(/[ =].*/, "", k); keys[k] = 1
                }
            }
        }
        /^\[/ && !done { printf "%s", top; done = 1 }
        /^\[/ { skip = index(heads, "|" $0 "|") > 0 }
        !done { k = $0; sub(/[ =].*/, "", k); if (k in keys) next }
        skip { next }
        { gsub(/"\.\.\//, "\"" dir "/../"); print }
        END { if (!done) printf "%s", top; print "\n" rest }' "$cfg" > "$out/$name.toml"
    for s in $seeds; do
        d=$out/$name-s$s
        [ -f "$d/bench.json" ] || "$gpc" evolve --config "$out/$name.toml" --seed "$s" \
            --out "$d" --force -q
    done
done
python3 - "$out" "$seeds" "${names[@]}" <<'PY'
import json, statistics, sys
out, seeds, names = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
def row(d):
    bench = json.load(open(f"{d}/bench.json"))
    rates = [s["controllers"][0]["success"]["rate"] * 100 for s in bench["suites"]]
    last = open(f"{d}/stats.csv").read().split("\n")[-2].split(",")
    head = open(f"{d}/stats.csv").readline().strip().split(",")
    stats = dict(zip(head, last))
    extra = (int(stats["evaluations"]), float(stats["mean_size"]), int(stats["steps"]) / 1e6,
             float(stats["wall_seconds"]))
    return rates, extra, [s["suite"] for s in bench["suites"]]
first = row(f"{out}/{names[0]}-s{seeds[0]}")[2]
extras = ["trees simulated", "final mean size", "control steps (M)", "seconds"]
print("| method | seed | " + " | ".join(first + extras) + " |")
print("|---" * (len(first) + len(extras) + 2) + "|")
fmt = lambda e: f"{e[0]} | {e[1]:.1f} | {e[2]:.1f} | {e[3]:.0f}"
for n in names:
    cols, ext = [], []
    for s in seeds:
        rates, extra, _ = row(f"{out}/{n}-s{s}")
        cols.append(rates)
        ext.append(extra)
        print(f"| {n} | {s} | " + " | ".join(f"{r:.0f}%" for r in rates) + f" | {fmt(extra)} |")
    med = [statistics.median(c[k] for c in cols) for k in range(len(first))]
    emed = [statistics.median(e[k] for e in ext) for k in range(len(extras))]
    print(f"| **{n}** | median | " + " | ".join(f"**{r:.0f}%**" for r in med) + f" | {fmt(emed)} |")
PY
