#!/usr/bin/env bash
# Regenerates the preview GIFs of the README with the built-in model (fixed seed, the `sample`
# defaults: 96 frames, DDIM-20, post-processing on): docs/images/<content>_<style>.gif, and one
# restyled clip beside its input in one GIF: a generated active walk (not a dataset take: no piece
# of the data goes into the repository) restyled to elderly with the `transfer` defaults. The pair
# is drawn at 300 pixels a panel to stay near 1.3 MB.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${BIN:-target/release/stylemotion}"
[ -x "$BIN" ] || cargo build --release -p stylemotion
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p docs/images
for pair in walk:elderly walk:feminine run:exhausted raise-up-both-hands:youthful; do
  content="${pair%%:*}"
  style="${pair#*:}"
  "$BIN" sample --content "$content" --style "$style" --seed 1 --out "$tmp"
  cp "$tmp/${content}_${style}_seed1_000.gif" "docs/images/${content}_${style}.gif"
done
"$BIN" sample --content walk --style active --seed 1 --out "$tmp/in"
"$BIN" transfer "$tmp/in/walk_active_seed1_000.bvh" --style elderly --no-preview --out "$tmp/out"
"$BIN" view "$tmp/in/walk_active_seed1_000.bvh" "$tmp/out/walk_active_seed1_000_to_elderly.bvh" \
  --label "input: walk, active" --label "restyled: elderly" --size 300 \
  --out docs/images/transfer_walk_active_to_elderly.gif
rm -f docs/images/transfer_input_walk_active.gif
ls -l docs/images
