#!/usr/bin/env bash
# Two brittle binaries side by side on whole `brittle run`s of an FCC block (its default
# observation every 10 steps and every output), alternated in one script: each run's
# particle-steps/s from its summary.json (stepping and observing) and its wall time and
# peak resident memory from /usr/bin/time.
#
# Usage: bench/compare-fcc-run.sh OLD_BINARY NEW_BINARY [N] [STEPS] [REPEATS]
# (an N x N x N-layer block of the 3D al2o3, the reference pulse; 60, 300, 2 by default)
set -euo pipefail
old="$1"; new="$2"; n="${3:-60}"; steps="${4:-300}"; repeats="${5:-2}"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
sets=(--set lattice.kind=fcc --set "lattice.nx=$n" --set "lattice.ny=$n" --set "lattice.nz=$n"
  --set "run.steps=$steps")
peak_kb() { sed -n 's/^\s*Maximum resident set size (kbytes): //p' "$1"; }
wall() { sed -n 's/^\s*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$1"; }
pss() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particle_steps_per_second'])" "$1"; }
printf '%-8s %-6s %-4s %-8s %-8s %18s %10s %10s\n' block steps prec binary threads particle-steps/s wall peak_MB
for prec in f32 f64; do
  for threads in 1 2; do
    for r in $(seq "$repeats"); do
      for spec in "old:$old" "new:$new"; do
        IFS=: read -r name bin <<<"$spec"
        out="$tmp/$name"; rm -rf "$out"
        /usr/bin/time -v "$bin" run "${sets[@]}" --set "precision=$prec" --threads "$threads" \
          --out "$out" >/dev/null 2>"$tmp/time"
        printf '%-8s %-6s %-4s %-8s %-8s %18.3e %10s %10.0f\n' "${n}^3" "$steps" "$prec" "$name" \
          "$threads" "$(pss "$out/summary.json")" "$(wall "$tmp/time")" "$(( $(peak_kb "$tmp/time") / 1024 ))"
      done
    done
  done
done
