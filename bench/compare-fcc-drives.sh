#!/bin/bash
# The FCC fused step with and without the experiments' drives, each beside the reference
# step in one process, alternated: brittle bench --fcc N --fcc-set ... (CPU rows only).
# Usage: bench/compare-fcc-drives.sh [N] [STEPS] [ROUNDS]
set -euo pipefail
N=${1:-60}; STEPS=${2:-200}; ROUNDS=${3:-2}
B=${BRITTLE:-./target/release/brittle}
for i in $(seq "$ROUNDS"); do
  echo "== round $i: plain"
  $B bench --fcc "$N" --fcc-steps "$STEPS" --engine cpu | grep fcc
  echo "== round $i: tension z, damping"
  $B bench --fcc "$N" --fcc-steps "$STEPS" --engine cpu --fcc-set impact.f_max=0 \
    --fcc-set 'tension={"axis":"z","strain_rate":1e5}' --fcc-set run.damping=1e8 | grep fcc
  echo "== round $i: sphere"
  $B bench --fcc "$N" --fcc-steps "$STEPS" --engine cpu --fcc-set impact.f_max=0 \
    --fcc-set 'projectile={"radius":8,"density":3800,"speed":1000}' | grep fcc
done
