#!/usr/bin/env bash
# End-to-end check of bench/gpu-check.sh on Mesa lavapipe (software Vulkan) with small
# sizes, so that on a real GPU the script only has to run. Builds the pack
# (bench/gpu-pack.sh; GPU_CHECK_NO_PACK=1 keeps an existing one), runs the check with the
# packed Vulkan loader (the path a GPU machine without one takes), then confirms that
# every step ran and that report.md has every section. 3 to 6 minutes on 2 cores
# (at most 9.5: the budget).
#
# Usage: bench/gpu-check-lavapipe.sh [OUTDIR]   (default target/gpu-check-lavapipe)
# Any GPU_CHECK_* setting given in the environment wins over the small sizes below.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
out="${1:-$repo/target/gpu-check-lavapipe}"

if [ "${GPU_CHECK_NO_PACK:-0}" != 1 ] || [ ! -x "$repo/target/gpu-pack/brittle" ]; then
  bench/gpu-pack.sh
fi

export GPU_CHECK_BUDGET="${GPU_CHECK_BUDGET:-570}"
export GPU_CHECK_STEPS="${GPU_CHECK_STEPS:-200}"
export GPU_CHECK_REPLICAS="${GPU_CHECK_REPLICAS:-1,4,16}"
export GPU_CHECK_CPU_ENSEMBLE="${GPU_CHECK_CPU_ENSEMBLE:-4}"
export GPU_CHECK_SEEDS="${GPU_CHECK_SEEDS:-8}"
export GPU_CHECK_ENSEMBLE_STEPS="${GPU_CHECK_ENSEMBLE_STEPS:-1000}"
export GPU_CHECK_KT_STEPS="${GPU_CHECK_KT_STEPS:-100}"
export GPU_CHECK_KT_REPLICAS="${GPU_CHECK_KT_REPLICAS:-4}"
export GPU_CHECK_QUICK="${GPU_CHECK_QUICK:-1}"
export GPU_CHECK_LOADER="${GPU_CHECK_LOADER:-packed}"
export GPU_CHECK_FCC="${GPU_CHECK_FCC:-20}"
export GPU_CHECK_FCC_REPLICAS="${GPU_CHECK_FCC_REPLICAS:-4}"
export GPU_CHECK_TIMEOUT_PARITY="${GPU_CHECK_TIMEOUT_PARITY:-150}"
export GPU_CHECK_TIMEOUT_BENCH="${GPU_CHECK_TIMEOUT_BENCH:-60}"
export GPU_CHECK_TIMEOUT_ENSEMBLE_GPU="${GPU_CHECK_TIMEOUT_ENSEMBLE_GPU:-60}"
export GPU_CHECK_TIMEOUT_ENSEMBLE_CPU="${GPU_CHECK_TIMEOUT_ENSEMBLE_CPU:-60}"
export GPU_CHECK_TIMEOUT_KERNELS="${GPU_CHECK_TIMEOUT_KERNELS:-60}"
export GPU_CHECK_TIMEOUT_PAPER_GPU="${GPU_CHECK_TIMEOUT_PAPER_GPU:-330}"
export GPU_CHECK_TIMEOUT_PAPER_CPU="${GPU_CHECK_TIMEOUT_PAPER_CPU:-90}"

rm -rf "$out"
check_rc=0
bench/gpu-check.sh "$out" || check_rc=$?

problems=()
for step in parity bench ensemble-gpu ensemble-cpu fcc-gpu fcc-cpu fcc-bench kernels paper-gpu paper-cpu; do
  st="$(awk -F'\t' -v s="$step" '$1 == s { print $2 }' "$out/steps.tsv")"
  case "$st" in
    passed | "no flag yet" | "not offered") ;;
    *) problems+=("step $step: ${st:-missing}") ;;
  esac
done
for section in '| step | status |' '#### `brittle bench' '#### Reference ensemble' \
  '#### Per-kernel times' '#### `brittle paper' '**Adapter used**' 'Wall time GPU/CPU'; do
  grep -qF -- "$section" "$out/report.md" || problems+=("report.md lacks '$section'")
done
IFS=, read -r -a counts <<<"$GPU_CHECK_REPLICAS"
for n in "${counts[@]}"; do
  grep -qE "^\| gpu \| f32 \| $n \| - \|" "$out/report.md" || problems+=("report.md lacks the GPU row for $n replicas")
done
if [ "$GPU_CHECK_LOADER" = packed ]; then
  grep -q "^vulkan library opened: .*gpu-pack/lib/libvulkan.so.1" "$out/setup.txt" ||
    problems+=("brittle did not open the packed Vulkan loader")
fi

echo
cat "$out/report.md"
echo
echo "lavapipe check: gpu-check.sh exited $check_rc; outputs in $out"
if [ "${#problems[@]}" -gt 0 ]; then
  printf 'lavapipe check FAILED: %s\n' "${problems[@]}" >&2
  exit 1
fi
echo "lavapipe check OK: every step ran and report.md is complete"
