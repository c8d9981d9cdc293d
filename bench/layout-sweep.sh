#!/usr/bin/env bash
# brittle binaries over a sweep of memory layouts, alternated: with address-space
# randomisation off (setarch -R), each layout pads the environment by a different size,
# which moves the main thread's stack, and with it the engine's stack frames, against its
# heap arrays. The CPU engine's speed depends on that layout, by up to 1.7x on the
# reference case (bench/RESULTS.md, "What bounds the row kernel"), so a comparison of two
# binaries should average over the same layouts rather than trust a few runs.
#
# Usage: bench/layout-sweep.sh [-n LAYOUTS] BINARY... -- RUN_ARGS...
#   e.g. bench/layout-sweep.sh -n 16 old/brittle target/release/brittle -- \
#          --set impact.f_max=0.75 --set run.steps=20000
# Each binary runs `run RUN_ARGS --out TMP` pinned to the last core; prints each run's
# particle-steps/s (from summary.json), then each binary's mean, median and range, and
# each binary's mean over the first's.
set -euo pipefail
layouts=16
if [ "${1:-}" = "-n" ]; then layouts="$2"; shift 2; fi
bins=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do bins+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
if [ ${#bins[@]} -eq 0 ]; then
  echo "usage: $0 [-n LAYOUTS] BINARY... -- RUN_ARGS..." >&2
  exit 2
fi
command -v setarch >/dev/null || { echo "setarch (util-linux) is needed" >&2; exit 2; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
core=$(( $(nproc) - 1 ))
pss() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particle_steps_per_second'])" "$1"; }
printf '%-8s' layout; for b in "${bins[@]}"; do printf ' %14s' "$(basename "$(dirname "$b")")/$(basename "$b")"; done; echo
for l in $(seq 0 $(( layouts - 1 ))); do
  # Pads spread over a 4 KiB page: the stack's offset in a page is what moves.
  pad=$(( l * 4096 / layouts ))
  printf '%-8s' "$pad"
  for i in "${!bins[@]}"; do
    out="$tmp/out"; rm -rf "$out"
    PAD_LAYOUT="$(head -c "$pad" /dev/zero | tr '\0' x)" \
      setarch -R taskset -c "$core" "${bins[$i]}" run "$@" --out "$out" >"$tmp/log" 2>&1 ||
      { echo; echo "${bins[$i]} failed:" >&2; tail -5 "$tmp/log" >&2; exit 1; }
    r="$(pss "$out/summary.json")"
    echo "$r" >>"$tmp/rates.$i"
    printf ' %14.3e' "$r"
  done
  echo
done
python3 - "$tmp" "${#bins[@]}" <<'EOF'
import statistics, sys
tmp, n = sys.argv[1], int(sys.argv[2])
rates = [[float(x) for x in open(f"{tmp}/rates.{i}")] for i in range(n)]
for i, r in enumerate(rates):
    ratio = statistics.mean(r) / statistics.mean(rates[0])
    print(f"binary {i + 1}: mean {statistics.mean(r):.3e}  median {statistics.median(r):.3e}  "
          f"range {min(r):.3e}-{max(r):.3e}  mean / binary 1's {ratio:.3f}")
EOF
