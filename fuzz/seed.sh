#!/usr/bin/env bash
# Seeds the fuzz corpus from the bundled inputs: every scene (kind byte 0), sweep (1),
# corridor wall file (2), map YAML (3) and the smaller map images (4).
set -euo pipefail
cd "$(dirname "$0")/.."
out=fuzz/corpus/inputs
mkdir -p "$out"
i=0
for f in scenes/*.toml scenes/regression/*.toml; do { printf '\x00'; cat "$f"; } > "$out/seed-scene-$i"; i=$((i+1)); done
for f in scenes/sweeps/fig*.toml; do { printf '\x01'; cat "$f"; } > "$out/seed-sweep-$i"; i=$((i+1)); done
for f in assets/corridors/*.txt; do { printf '\x02'; cat "$f"; } > "$out/seed-corridor-$i"; i=$((i+1)); done
for f in assets/maps/*.yaml assets/maps/real/*/*.yaml; do { printf '\x03'; cat "$f"; } > "$out/seed-map-yaml-$i"; i=$((i+1)); done
for f in assets/maps/*.pgm; do { printf '\x04'; cat "$f"; } > "$out/seed-map-image-$i"; i=$((i+1)); done
echo "seeded $i inputs into $out"
