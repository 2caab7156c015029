#!/usr/bin/env bash
# The paper's Tables 2 and 3 on Bandai-Namco: the full model in both forms of the physical loss
# (with and without the ᾱ_t weighting), the four ablations and the two baselines, all with the same
# preset, steps, batch and seed. One run at a time; rerunning the script resumes where it stopped
# (finished runs are skipped by `train --resume`, finished evaluations by their report.json).
#
#   scripts/paper_table.sh [train|classifiers|eval|table|all]
#     environment: DATA, OUT, STEPS, PRESET, BATCH, SEED, BIN; for the evaluation EVAL_N, EVAL_REPEATS,
#     EVAL_TRANSFER (restyled windows per repeat), EVAL_SAMPLER, EVAL_STEPS, EVAL_SEED
#
# Stages: train (every run), classifiers (once, into $OUT/classifiers), eval (every run into
# $OUT/<name>/eval with the same classifiers, N and seeds), table ($OUT/table.md from the reports).
set -euo pipefail
cd "$(dirname "$0")/.."

DATA="${DATA:-../shared/data/bandai-namco}"
OUT="${OUT:-runs/table}"
STEPS="${STEPS:-2000}"
PRESET="${PRESET:-tiny}"
BATCH="${BATCH:-64}"
SEED="${SEED:-0}"
BIN="${BIN:-target/release/stylemotion}"
STAGE="${1:-all}"
EVAL_N="${EVAL_N:-1000}"
EVAL_REPEATS="${EVAL_REPEATS:-5}"
EVAL_TRANSFER="${EVAL_TRANSFER:-100}"
EVAL_SAMPLER="${EVAL_SAMPLER:-ddim}"
EVAL_STEPS="${EVAL_STEPS:-50}"
EVAL_SEED="${EVAL_SEED:-0}"
# The classifiers shipped with the default model (trained on the training split only), so that
# the table and the model card are scored by the same frozen networks.
CLASSIFIERS="${CLASSIFIERS:-models/default/classifiers}"

# name|extra train flags, every loss setting explicit so that the rows do not depend on the presets'
# defaults. The first ablations and the baselines use the paper's form of the physical loss, as
# written; the `-abar` ablations repeat them with the ᾱ_t weighting of the adversarial and physical
# terms. Every row is the paper's ε-prediction (PAPER_FORM below) without stylemotion's geometric
# terms, so the table stays the paper's even though the presets now predict x0.
PAPER_FORM="--prediction eps"
RUNS=(
  "full|--ablate geometric --physical-form literal --alpha-bar-weighting false"
  "full-matched|--ablate geometric --physical-form matched --alpha-bar-weighting false"
  "full-abar|--ablate geometric --physical-form literal --alpha-bar-weighting true"
  "full-matched-abar|--ablate geometric --physical-form matched --alpha-bar-weighting true"
  "no-foot|--ablate foot,geometric --physical-form literal --alpha-bar-weighting false"
  "no-root|--ablate root,geometric --physical-form literal --alpha-bar-weighting false"
  "no-physical|--ablate physical,geometric --physical-form literal --alpha-bar-weighting false"
  "no-disc|--ablate disc,geometric --physical-form literal --alpha-bar-weighting false"
  "ddpm|--baseline ddpm --physical-form literal --alpha-bar-weighting false"
  "findlay|--baseline findlay --physical-form literal --alpha-bar-weighting false"
  "no-foot-abar|--ablate foot,geometric --physical-form literal --alpha-bar-weighting true"
  "no-root-abar|--ablate root,geometric --physical-form literal --alpha-bar-weighting true"
  "no-physical-abar|--ablate physical,geometric --physical-form literal --alpha-bar-weighting true"
  "no-disc-abar|--ablate disc,geometric --physical-form literal --alpha-bar-weighting true"
  "findlay-abar|--baseline findlay --physical-form matched --alpha-bar-weighting true"
)

if [ ! -x "$BIN" ]; then
  cargo build --release -p stylemotion
fi
mkdir -p "$OUT"

train_all() {
  for spec in "${RUNS[@]}"; do
    name="${spec%%|*}"
    flags="${spec#*|}"
    dir="$OUT/$name"
    resume=()
    if [ -f "$dir/checkpoint.smck" ]; then resume=(--resume); fi
    echo "== train $name ($flags) =="
    start=$(date +%s)
    # shellcheck disable=SC2086 # flags are word lists by design
    "$BIN" train --data "$DATA" --preset "$PRESET" --batch "$BATCH" --seed "$SEED" --steps "$STEPS" \
      --checkpoint-every 500 --out "$dir" "${resume[@]}" $PAPER_FORM $flags
    echo "$name: $(( $(date +%s) - start )) s" >> "$OUT/train-times.txt"
  done
}

classifiers() {
  if [ -f "$CLASSIFIERS/classifiers.json" ]; then
    echo "== classifiers: $CLASSIFIERS exists, kept =="
    return
  fi
  echo "== train classifiers into $CLASSIFIERS =="
  start=$(date +%s)
  "$BIN" train-classifiers --data "$DATA" --out "$CLASSIFIERS"
  echo "classifiers: $(( $(date +%s) - start )) s" >> "$OUT/eval-times.txt"
}

eval_all() {
  local steps=()
  if [ "$EVAL_SAMPLER" = ddim ]; then steps=(--steps "$EVAL_STEPS"); fi
  for spec in "${RUNS[@]}"; do
    name="${spec%%|*}"
    dir="$OUT/$name"
    if [ -f "$dir/eval/report.json" ]; then
      echo "== eval $name: report.json exists, skipped =="
      continue
    fi
    if [ ! -f "$dir/model.smm" ]; then
      echo "== eval $name: no model.smm yet, skipped =="
      continue
    fi
    if ! tail -n 1 "$dir/metrics.jsonl" | grep -q "\"step\":$STEPS,"; then
      echo "== eval $name: training has not reached step $STEPS yet, skipped =="
      continue
    fi
    echo "== eval $name =="
    start=$(date +%s)
    "$BIN" eval --model "$dir" --data "$DATA" --classifiers "$CLASSIFIERS" -n "$EVAL_N" --repeats "$EVAL_REPEATS" \
      --transfer "$EVAL_TRANSFER" --sampler "$EVAL_SAMPLER" "${steps[@]}" --seed "$EVAL_SEED" --out "$dir/eval"
    echo "$name: $(( $(date +%s) - start )) s" >> "$OUT/eval-times.txt"
  done
}

# One Markdown row of a report's `generated` (or `real`) metrics, each mean ± 95 % CI.
JQ_ROW='
  def r(d): . * pow(10; d) | round / pow(10; d);
  def ci(d): "\(.mean | r(d)) ± \(.ci95 | r(d))";
  def cell(m): m as $m | "\($m.fid_test | ci(3)) | \($m.fid_train | ci(3)) | \($m.content_accuracy | ci(3)) | \($m.style_accuracy | ci(3)) | \($m.diversity | ci(3)) | \($m.multimodality | ci(3)) | \($m.foot_skating | ci(4)) | \($m.jitter | ci(1))";
  def transfer: if .transfer then "\(.transfer.style_accuracy | ci(3)) | \(.transfer.content_accuracy | ci(3))" else "– | –" end;
'

table() {
  local out="$OUT/table.md" first=""
  {
    echo "# Comparison table ($PRESET preset, $STEPS steps, batch $BATCH, seed $SEED)"
    echo
    echo "Each figure is mean ± 1.96·σ/√R over R repeats (see each run's eval/report.md for N, R and the sampler)."
    echo "The real row's FID vs test is the floor (N real training windows against the test windows)."
    echo
    echo "| run | FID test ↓ | FID train ↓ | content acc ↑ | style acc ↑ | diversity → | multimodality → | foot skating ↓ | jitter m/s³ → | transfer style acc ↑ | transfer content acc ↑ |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|"
    for spec in "${RUNS[@]}"; do
      name="${spec%%|*}"
      report="$OUT/$name/eval/report.json"
      if [ ! -f "$report" ]; then
        echo "| $name | not evaluated yet | | | | | | | | | |"
        continue
      fi
      first="${first:-$report}"
      jq -r "$JQ_ROW"' "| '"$name"' | \(cell(.generated)) | \(transfer) |"' "$report"
    done
    if [ -n "$first" ]; then
      jq -r "$JQ_ROW"' "| real data | \(cell(.real)) | \(if .transfer then "\(.transfer.input_style_accuracy | ci(3)) | \(.transfer.input_content_accuracy | ci(3))" else "– | –" end) |"' "$first"
      echo
      jq -r '"Settings: N = \(.settings.n), R = \(.settings.repeats), sampler \(.settings.sampler) \(.settings.ddim_steps // "") steps, classifiers \(.classifiers) (test accuracy content \(.classifier_test_accuracy.content * 1000 | round / 10) %, style \(.classifier_test_accuracy.style * 1000 | round / 10) %)."' "$first"
    fi
  } > "$out"
  echo "wrote $out"
}

case "$STAGE" in
  train) train_all ;;
  classifiers) classifiers ;;
  eval) classifiers; eval_all ;;
  table) table ;;
  all) train_all; classifiers; eval_all; table ;;
  *) echo "unknown stage $STAGE (expected train, classifiers, eval, table or all)" >&2; exit 2 ;;
esac
