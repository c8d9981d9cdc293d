#!/usr/bin/env bash
# An FCC run on the GPU engine observed every 10 steps (a run's default) and every 500,
# for two builds of brittle alternated in one script: what an observation costs.
# Usage: bench/compare-fcc-observe.sh OLD_BRITTLE NEW_BRITTLE [ROUNDS] (lavapipe or a card:
# WGPU_BACKEND=vulkan picks the Vulkan adapter).
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run() {
  local bin=$1 every=$2
  local t0=$(date +%s.%N)
  "$bin" run --engine gpu --out "$out/run" --bonds broken \
    --set lattice.kind=fcc --set lattice.nx=41 --set lattice.ny=40 --set lattice.nz=40 \
    --set impact.radius=8 --set impact.f_max=0.5 \
    --set run.steps=500 --set run.observe_every="$every" > /dev/null
  local t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc
}
printf 'round build observe_every seconds\n'
for r in $(seq "$rounds"); do
  for every in 10 500; do
    for b in old new; do
      bin=$old; [ "$b" = new ] && bin=$new
      printf '%s %s %s %s\n' "$r" "$b" "$every" "$(run "$bin" "$every")"
    done
  done
done
