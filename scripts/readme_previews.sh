#!/usr/bin/env bash
# Regenerates the preview GIFs of the README with the built-in model (fixed seeds, DDPM-1000,
# post-processing on): docs/images/<content>_<style>.gif.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${BIN:-target/release/stylemotion}"
[ -x "$BIN" ] || cargo build --release -p stylemotion
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p docs/images
for pair in walk:elderly walk:feminine run:exhausted walk:angry; do
  content="${pair%%:*}"
  style="${pair#*:}"
  "$BIN" sample --content "$content" --style "$style" --frames 96 --seed 1 --out "$tmp"
  cp "$tmp/${content}_${style}_seed1_000.gif" "docs/images/${content}_${style}.gif"
done
ls -l docs/images
