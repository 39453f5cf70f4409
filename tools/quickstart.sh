#!/usr/bin/env bash
# The quick start: VILD against GAIL and BC on mixed-quality demonstrations that it makes itself
# (no outside data; about 4-6 minutes on 2 cores after the build, see README.md):
#   1. builds vild if needed (tools/build.sh installs the dependencies first)
#   2. trains two demonstrator policies at once: an expert (SAC on Pendulum-v0, EXPERT_STEPS) and a
#      novice (the same SAC stopped after NOVICE_STEPS, before it learned to swing up)
#   3. collects ten demonstrators with Gaussian noise u = a + N(0, sigma_k^2): GOOD_LEVELS from the
#      expert (1000 pairs each), the noisier BAD_LEVELS from the novice (3000 pairs each), so 92% of
#      the data is bad (the levels are the spec's "levels", the files its "demos")
#   4. trains VILD (IS), GAIL and BC on all ten, seeds 1 to 3, two runs at a time (the experiment
#      spec tools/experiments/quickstart.json)
#   5. prints the results table (final score per method with the t-test's bold marks; VILD's
#      estimated covariance of each demonstrator next to sigma_k^2, with the rank correlation),
#      writes the plots and says what the table shows, read from the report's files
# Everything lands in $OUT (default runs/quickstart). Rerunning continues where it stopped:
# finished steps are skipped, interrupted runs resume from their checkpoints.
# Environment: OUT=dir, JOBS=n (default 2), VILD=path/to/vild (default build/vild, built if needed).
# Installed (<prefix>/share/vild/tools/quickstart.sh, e.g. from the Debian package): runs in the
# current directory with <prefix>/bin/vild.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
INSTALLED=0
if [ -f "$ROOT/CMakeLists.txt" ]; then
  cd "$ROOT"  # the source tree: everything relative to it, as before
elif [ -z "${VILD:-}" ]; then
  INSTALLED=1
  VILD=$ROOT/../../bin/vild
  [ -x "$VILD" ] || VILD=$(command -v vild)
fi
OUT=${OUT:-runs/quickstart}
JOBS=${JOBS:-2}
EXPERT_STEPS=${EXPERT_STEPS:-15000}
NOVICE_STEPS=${NOVICE_STEPS:-3000}
GOOD_LEVELS=0.01,0.05                     # together: the spec's "levels" (and its file names)
BAD_LEVELS=0.30,0.40,0.50,0.60,0.70,0.80,0.90,1.00
GOOD_PAIRS=1000
BAD_PAIRS=3000
SPEC=$ROOT/tools/experiments/quickstart.json
[ "$INSTALLED" = 1 ] || SPEC=tools/experiments/quickstart.json

if [ -z "${VILD:-}" ]; then
  VILD=build/vild
  if [ ! -x "$VILD" ] || ! "$VILD" experiment --help >/dev/null 2>&1; then
    echo "== building vild (tools/build.sh)"
    tools/build.sh
  fi
fi
t0=$(date +%s)
elapsed() { echo "$(( $(date +%s) - t0 ))s"; }
mkdir -p "$OUT"

# train_policy NAME STEPS: SAC on Pendulum-v0 into $OUT/NAME (skipped when finished, resumed when
# interrupted)
train_policy() {
  local dir=$OUT/$1
  if [ -f "$dir/summary.json" ]; then
    echo "   $1: finished earlier"
  elif [ -f "$dir/checkpoints/latest.pt" ]; then
    "$VILD" train --resume "$dir" --torch-threads 1 --quiet
  else
    rm -rf "$dir"
    "$VILD" train --env Pendulum-v0 --algo sac --steps "$2" --seed 1 --out "$dir" --sac.random-steps 2000 \
      --bootstrap-truncation --eval-every 1000 --eval-episodes 5 --final-window 3 --torch-threads 1 \
      --threads 1 --quiet
  fi
}
echo "== [$(elapsed)] 1/4 demonstrator policies: SAC on Pendulum-v0, expert $EXPERT_STEPS steps -> $OUT/expert," \
     "novice $NOVICE_STEPS steps -> $OUT/novice (at once)"
train_policy novice "$NOVICE_STEPS" &
novice_pid=$!
train_policy expert "$EXPERT_STEPS"
wait "$novice_pid"

echo "== [$(elapsed)] 2/4 demonstrations: 10 demonstrators, Gaussian noise std $GOOD_LEVELS (expert," \
     "$GOOD_PAIRS pairs each) and $BAD_LEVELS (novice, $BAD_PAIRS pairs each) -> $OUT/demos"
demo_files() {  # the files the spec reads, one per level
  local lv
  for lv in ${GOOD_LEVELS//,/ }; do echo "$OUT/demos/Pendulum-v0_TRAJ-N${GOOD_PAIRS}_normal$lv.h5"; done
  for lv in ${BAD_LEVELS//,/ }; do echo "$OUT/demos/Pendulum-v0_TRAJ-N${BAD_PAIRS}_normal$lv.h5"; done
}
missing=0
for f in $(demo_files); do [ -f "$f" ] || missing=1; done
if [ "$missing" = 0 ]; then
  echo "   collected earlier"
else
  rm -rf "$OUT/demos"
  "$VILD" collect --env Pendulum-v0 --expert "$OUT/expert" --noise normal --levels "$GOOD_LEVELS" --pairs "$GOOD_PAIRS" \
    --seed 1 --out "$OUT/demos"
  "$VILD" collect --env Pendulum-v0 --expert "$OUT/novice" --noise normal --levels "$BAD_LEVELS" --pairs "$BAD_PAIRS" \
    --seed 1 --out "$OUT/demos"
fi

echo "== [$(elapsed)] 3/4 imitation: VILD (IS), GAIL, BC ($SPEC, $JOBS at a time)"
train_help=$("$VILD" train --help 2>/dev/null || true)
if [[ "$train_help" != *"--method"* ]] || ! "$VILD" bc --help >/dev/null 2>&1; then
  echo "quickstart: this vild build has no imitation methods yet (\`vild train --method\`, \`vild bc\`);" >&2
  echo "            the demonstrations are ready in $OUT; rebuild and rerun to continue." >&2
  exit 1
fi
"$VILD" experiment run "$SPEC" --out "$OUT" --jobs "$JOBS"

echo "== [$(elapsed)] 4/4 report"
"$VILD" experiment report "$OUT"

# what the table shows, read from the report's own files (results.csv: one row per task x method;
# covariance.csv: VILD's estimates with the rank correlation); columns by their header names
results=$OUT/report/results.csv
cov=$OUT/report/covariance.csv
# csv_awk PROGRAM FILE: awk over a CSV file with its fields in f[c["column"]] (quoted fields as
# the report writes them: "a, b" and "" for a quote)
csv_awk() {
  awk 'function split_csv(line, out,    n, i, ch, field, q) {
         n = 0; field = ""; q = 0
         for (i = 1; i <= length(line); i++) {
           ch = substr(line, i, 1)
           if (q && ch == "\"" && substr(line, i + 1, 1) == "\"") { field = field ch; i++ }
           else if (ch == "\"") q = !q
           else if (ch == "," && !q) { out[++n] = field; field = "" }
           else field = field ch
         }
         out[++n] = field
         return n
       }
       { delete f; nf = split_csv($0, f) }
       NR == 1 { for (i = 1; i <= nf; i++) c[f[i]] = i; next }
       '"$1" "$2"
}
score() {  # the final score of a run, rounded ("?" without its summary.json)
  sed -n 's/.*"final_score": *\([-0-9.e+]*\).*/\1/p' "$1/summary.json" 2>/dev/null |
    awk '{ printf "%.0f", $1; found = 1 } END { if (!found) printf "?" }'
}
echo
echo "== quick start done in $(elapsed): table $OUT/report/results.md, plots $OUT/report/figures/"
echo "What you just saw: final scores (mean return of the last evaluations; the expert scored $(score "$OUT/expert")," \
     "the novice $(score "$OUT/novice")), mean +- s.e. over the seeds:"
csv_awk '{
  p = f[c["best"]] == 1 ? "best" : (f[c["p_vs_best"]] == "" ? "no t-test" : sprintf("t-test vs the best: p = %.2g", f[c["p_vs_best"]]))
  printf "   %-14s %6.0f +- %-5.0f (%d seeds; %s)%s\n", f[c["method_name"]], f[c["final_mean"]], f[c["final_se"]],
         f[c["seeds_scored"]], p, f[c["bold"]] == 1 ? ", bold" : ""
}' "$results"
best=$(csv_awk 'f[c["best"]] == 1 { print f[c["method_name"]]; exit }' "$results")
bold=$(csv_awk 'f[c["bold"]] == 1 && f[c["best"]] != 1 { printf "%s%s", n++ ? ", " : "", f[c["method_name"]] }' "$results")
behind=$(csv_awk 'f[c["bold"]] != 1 { printf "%s%s", n++ ? ", " : "", f[c["method_name"]] }' "$results")
if [ "$best" = "VILD (IS)" ] && [ -z "$bold" ]; then
  echo "-> VILD (IS) is best and the t-test (two-sided, p <= 0.01) tells $behind apart from it: they" \
       "imitate the whole mixture, most of which is the novice's, while VILD estimates each" \
       "demonstrator's noise and learns its reward mostly from the least noisy ones."
elif [ -n "$bold" ]; then
  echo "-> $best is best; the t-test cannot tell $bold from it at p <= 0.01 with these seeds" \
       "(bold)${behind:+, only $behind is behind}: this run does not show $best alone ahead" \
       "(README.md, the quick start, says what was measured)."
else
  echo "-> $best alone is best (the t-test tells $behind apart from it at p <= 0.01), not VILD (IS):" \
       "this run does not show the paper's point (README.md, the quick start, says what was measured)."
fi
rho=$(csv_awk 'f[c["method"]] == "vild_is" && f[c["spearman_mean"]] != "" { print f[c["spearman_mean"]]; exit }' "$cov" \
      2>/dev/null || true)
if [ -n "$rho" ]; then
  printf -- "-> VILD's estimated covariances C_k rank the demonstrators with Spearman %.2f against the added\n" "$rho"
  echo "   noise sigma_k^2 (1: the same order; the novice's own mistakes come on top of its noise)"
fi
echo "Next, the paper's experiment on the authors' data (TRPO, 5M steps per run, 35-50 min each on a 2-core AMD EPYC):"
echo "   $VILD experiment run halfcheetah --out runs/halfcheetah --jobs 2 --only normal/vild_is/,normal/gail/"
echo "   $VILD experiment report runs/halfcheetah    (tools/experiments/: a spec per figure and table)"
