#!/usr/bin/env bash
# Regenerates the preview GIFs of the README with the built-in model (fixed seed, the `sample`
# defaults: 96 frames, DDIM-20, post-processing on): docs/images/<content>_<style>.gif.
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
ls -l docs/images
