#!/usr/bin/env bash
# The measurements of results/adapt/README.md: `gridodom adapt` at its defaults (15 minutes, --holdout 0.3) on each
# real log, one after the other, alone on the machine. Each run's log, holdout table and record are copied here.
#   bash results/adapt/run.sh [LOG ...]        (default: intel aces freiburg-079; logs in data/logs/)
set -euo pipefail
cd "$(dirname "$0")/../.."
logs=("$@")
[ ${#logs[@]} -gt 0 ] || logs=(intel aces freiburg-079)
for name in "${logs[@]}"; do
  out=runs/adapt-$name
  mkdir -p results/adapt/$name
  { echo "# $(date -u +%FT%TZ) $(uptime)"; grep -m1 'model name' /proc/cpuinfo; } > results/adapt/$name/machine.txt
  start=$(date +%s)
  gridodom adapt data/logs/$name-corrected.log.gz --out $out --fresh --no-progress 2>&1 \
    | grep -v 'UserWarning\|return \[read_carmen' | tee results/adapt/$name/adapt.log
  echo "wall $(( $(date +%s) - start )) s" | tee -a results/adapt/$name/adapt.log
  cp $out/holdout.csv $out/holdout.md $out/adapt.json $out/labels.json results/adapt/$name/
done
