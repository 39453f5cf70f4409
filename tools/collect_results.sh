#!/usr/bin/env bash
# tools/collect_results.sh EXPERIMENT_DIR RESULTS_DIR: copies what the repository keeps of an
# experiment (`vild experiment run --out EXPERIMENT_DIR`) into RESULTS_DIR (e.g. results/walker2d):
# spec.json, and per run <task>/<method>/seed<S>/{config.toml,progress.csv,summary.json} (no
# checkpoints, no metrics.csv). A run still going keeps its progress.csv and config.toml so far and
# has no summary.json. `vild experiment report RESULTS_DIR` then regenerates the tables and figures.
set -euo pipefail
if [[ $# -ne 2 ]]; then
  echo "usage: $0 EXPERIMENT_DIR RESULTS_DIR" >&2
  exit 2
fi
src=$1 dst=$2
if [[ ! -f "$src/spec.json" || ! -d "$src/runs" ]]; then
  echo "$0: '$src' has no spec.json and runs/: give the --out directory of \`vild experiment run\`" >&2
  exit 2
fi
mkdir -p "$dst"
cp "$src/spec.json" "$dst/spec.json"
n=0
while IFS= read -r -d '' run; do
  rel=${run#"$src/runs/"}
  [[ -f "$run/progress.csv" ]] || continue
  mkdir -p "$dst/$rel"
  for f in config.toml progress.csv summary.json; do
    if [[ -f "$run/$f" ]]; then cp "$run/$f" "$dst/$rel/$f"; else rm -f "$dst/$rel/$f"; fi
  done
  n=$((n + 1))
done < <(find "$src/runs" -mindepth 3 -maxdepth 3 -type d -name 'seed*' -print0 | sort -z)
echo "$0: $n run(s) of $src in $dst"
