#!/usr/bin/env bash
# The CPU engine on aarch64 (NEON, the target's baseline vector instructions, which the
# engine's portable step compiles to), built here and run under qemu-user beside the
# native build: the same config and seed must give the same result files, byte for byte.
# qemu's speed says nothing about a real ARM core's; this checks that it builds and what
# it computes.
#
# Needs: `rustup target add aarch64-unknown-linux-gnu`, and
# `apt-get install -y gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user`.
# Usage: bench/aarch64-check.sh [OUT_DIR]   (default /tmp/brittle-aarch64)
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in aarch64-linux-gnu-gcc qemu-aarch64; do
    if ! command -v "$tool" > /dev/null; then
        echo "SKIPPED: $tool missing (apt-get install -y gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user)"
        exit 0
    fi
done
if ! rustup target list --installed | grep -q '^aarch64-unknown-linux-gnu$'; then
    echo "SKIPPED: the aarch64 target is missing (rustup target add aarch64-unknown-linux-gnu)"
    exit 0
fi
out=${1:-/tmp/brittle-aarch64}
rm -rf "$out"
mkdir -p "$out"
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
cargo build --release --quiet --bin brittle
cargo build --release --quiet --target aarch64-unknown-linux-gnu --bin brittle
x86=target/release/brittle
arm=(qemu-aarch64 -L /usr/aarch64-linux-gnu target/aarch64-unknown-linux-gnu/release/brittle)

# name | --set overrides (space-separated KEY=VALUE) | extra flags
cases=(
    "reference f32||"
    "reference f64|precision=f64|"
    "microcracks, 2 threads|microstructure.microcracks.fraction=0.05 seed=3 lattice.nx=400 lattice.ny=401 run.steps=600|--threads 2"
    "Potts grains|microstructure.grains.radius=4 microstructure.grains.gb_energy_ratio=0.5 run.steps=2000|"
    "fcc block|lattice.kind=fcc lattice.nx=24 lattice.ny=25 lattice.nz=8 run.steps=600|"
)
failed=0
printf '| case | files compared | same | x86_64 s | aarch64 (qemu) s |\n|---|---|---|---:|---:|\n'
for c in "${cases[@]}"; do
    IFS='|' read -r name sets flags <<< "$c"
    args=()
    for kv in $sets; do args+=(--set "$kv"); done
    # shellcheck disable=SC2206
    args+=($flags)
    dir="$out/$(echo "$name" | tr 'A-Z' 'a-z' | tr -cs 'a-z0-9\n' '-')"
    t0=$(date +%s.%N)
    "$x86" run "${args[@]}" --out "$dir/x86_64" > "$dir.x86.log" 2>&1
    t1=$(date +%s.%N)
    "${arm[@]}" run "${args[@]}" --out "$dir/aarch64" > "$dir.arm.log" 2>&1
    t2=$(date +%s.%N)
    same=yes
    files=()
    for f in bonds.csv timeseries.csv fragments.csv; do
        [ -f "$dir/x86_64/$f" ] || continue
        files+=("$f")
        if ! cmp -s "$dir/x86_64/$f" "$dir/aarch64/$f"; then
            same="no ($f)"
            failed=1
        fi
    done
    printf '| %s | %s | %s | %.1f | %.1f |\n' "$name" "${files[*]}" "$same" \
        "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)"
done
exit $failed
