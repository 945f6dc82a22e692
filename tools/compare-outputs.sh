#!/usr/bin/env bash
# Runs every shipped scenario (examples/scenarios/*.toml: `smc run`, and `smc sweep` for the
# *-sweep.toml files) with two smc binaries and compares their outputs byte for byte:
# trajectory.csv, metrics.json (with its "wall_seconds" line removed: a wall-clock time),
# scenario.toml; runs.csv, summary.json, sweep.json. Figures are skipped (--no-figures).
# Usage: tools/compare-outputs.sh OLD_SMC NEW_SMC [RUNS]   (RUNS per sweep, default 64)
# Exit 0 when every output is identical; prints one line per scenario.
set -uo pipefail
old=$1; new=$2; runs=${3:-64}
cd "$(dirname "$0")/.."
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail=0
for f in examples/scenarios/*.toml; do
  name=$(basename "$f" .toml)
  for which in old new; do
    bin=${!which}
    out="$work/$which/$name"
    mkdir -p "$work/$which"
    if [[ $name == *-sweep ]]; then
      RAYON_NUM_THREADS=2 "$bin" sweep "$f" --runs "$runs" --seed 2026 --out "$out" --quiet --no-figures \
        >"$work/$which/$name.log" 2>&1
    else
      "$bin" run "$f" --out "$out" --quiet --no-figures >"$work/$which/$name.log" 2>&1
    fi
    echo "exit $?" >>"$work/$which/$name.log"
    [[ -f $out/metrics.json ]] && sed -i '/"wall_seconds"/d' "$out/metrics.json"
  done
  if diff -r "$work/old/$name" "$work/new/$name" >/dev/null 2>&1 &&
     diff "$work/old/$name.log" "$work/new/$name.log" >/dev/null 2>&1; then
    echo "same       $name ($(ls "$work/new/$name" 2>/dev/null | tr '\n' ' '))"
  else
    echo "DIFFERENT  $name"; fail=1
    diff -r "$work/old/$name" "$work/new/$name" | head -5
    diff "$work/old/$name.log" "$work/new/$name.log" | head -5
  fi
done
exit $fail
