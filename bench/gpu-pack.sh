#!/usr/bin/env bash
# Builds the pack that bench/gpu-check.sh runs on a GPU machine without a Rust toolchain
# or network: the stripped release `brittle` binary, the stripped release test binaries of
# tests/gpu_parity.rs, tests/gpu_fcc.rs, tests/gpu_windows.rs and tests/gpu_fcc_windows.rs, this machine's Vulkan loader (for a GPU machine that lacks one),
# a MANIFEST and SHA256SUMS, in target/gpu-pack/ (ignored by git: name it explicitly when
# the working tree is sent). Fails if the pack is over 60 MiB.
#
# Usage: bench/gpu-pack.sh            (honours CARGO_TARGET_DIR and CARGO)
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
pack="$repo/target/gpu-pack"
limit=$((60 * 1024 * 1024))
cargo="${CARGO:-cargo}"

die() {
  echo "gpu-pack: $*" >&2
  exit 1
}

for tool in "$cargo" strip sha256sum; do
  command -v "$tool" >/dev/null 2>&1 || die "needs '$tool' on PATH"
done

log="$(mktemp)"
trap 'rm -f "$log"' EXIT
echo "gpu-pack: building the release binary" >&2
"$cargo" build --release --bin brittle --message-format=json >"$log" ||
  die "cargo build --release failed"
bin="$(sed -n 's/.*"executable":"\([^"]*\/brittle\)".*/\1/p' "$log" | tail -n 1)"
if [ -z "$bin" ] || [ ! -x "$bin" ]; then die "cannot find the brittle executable in cargo's output"; fi

# The release test binaries of the GPU parity tests: 2D (tests/gpu_parity.rs), FCC
# (tests/gpu_fcc.rs), 2D samples and FCC blocks past one binding (tests/gpu_windows.rs,
# tests/gpu_fcc_windows.rs).
test_bin_of() {
  echo "gpu-pack: building the release test binary of tests/$1.rs" >&2
  "$cargo" test --release --test "$1" --no-run --message-format=json >"$log" ||
    die "cargo test --release --test $1 --no-run failed"
  local b
  b="$(sed -n "s/.*\"executable\":\"\([^\"]*\/$1-[0-9a-f]*\)\".*/\1/p" "$log" | tail -n 1)"
  if [ -z "$b" ] || [ ! -x "$b" ]; then
    die "cannot find the $1 test executable in cargo's output"
  fi
  echo "$b"
}
test_bin="$(test_bin_of gpu_parity)"
fcc_test_bin="$(test_bin_of gpu_fcc)"
windows_test_bin="$(test_bin_of gpu_windows)"
fcc_windows_test_bin="$(test_bin_of gpu_fcc_windows)"

# The Vulkan loader of this machine (the real file behind libvulkan.so.1).
loader=""
ldconfig_bin="$(command -v ldconfig || echo /sbin/ldconfig)"
if [ -x "$ldconfig_bin" ]; then
  loader="$("$ldconfig_bin" -p 2>/dev/null | awk '/libvulkan\.so\.1 .*x86-64/ { print $NF; exit }')"
fi
if [ -z "$loader" ]; then
  for d in /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/lib; do
    if [ -e "$d/libvulkan.so.1" ]; then
      loader="$d/libvulkan.so.1"
      break
    fi
  done
fi
[ -n "$loader" ] || die "no libvulkan.so.1 on this machine (apt-get install libvulkan1)"
loader="$(readlink -f "$loader")"

rm -rf "$pack"
mkdir -p "$pack/lib"
strip --strip-all -o "$pack/brittle" "$bin"
strip --strip-all -o "$pack/gpu_parity" "$test_bin"
strip --strip-all -o "$pack/gpu_fcc" "$fcc_test_bin"
strip --strip-all -o "$pack/gpu_windows" "$windows_test_bin"
strip --strip-all -o "$pack/gpu_fcc_windows" "$fcc_windows_test_bin"
cp "$loader" "$pack/lib/libvulkan.so.1"
chmod 755 "$pack/brittle" "$pack/gpu_parity" "$pack/gpu_fcc" "$pack/gpu_windows" "$pack/gpu_fcc_windows"
chmod 644 "$pack/lib/libvulkan.so.1"

# Highest GLIBC symbol version any packed ELF file needs.
glibc_of() {
  if command -v objdump >/dev/null 2>&1; then
    objdump -T "$1" 2>/dev/null | grep -o 'GLIBC_[0-9][0-9.]*' || true
  else
    grep -ao 'GLIBC_[0-9][0-9.]*' "$1" || true
  fi
}
glibc_max="$(for f in "$pack/brittle" "$pack/gpu_parity" "$pack/gpu_fcc" "$pack/gpu_windows" "$pack/gpu_fcc_windows" "$pack/lib/libvulkan.so.1"; do glibc_of "$f"; done |
  sed 's/^GLIBC_//' | sort -u -V | tail -n 1)"

commit="$(git rev-parse HEAD 2>/dev/null || echo unknown)"
dirty="no"
if [ -n "$(git status --porcelain --untracked-files=no 2>/dev/null)" ]; then
  dirty="yes (built from uncommitted changes)"
fi
size_of() { stat -c %s "$1"; }
total=0
for f in brittle gpu_parity gpu_fcc gpu_windows gpu_fcc_windows lib/libvulkan.so.1; do
  total=$((total + $(size_of "$pack/$f")))
done

(cd "$pack" && sha256sum brittle gpu_parity gpu_fcc gpu_windows gpu_fcc_windows lib/libvulkan.so.1 >SHA256SUMS)
{
  echo "commit=$commit"
  echo "dirty=$dirty"
  echo "built=$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "host=$(uname -srm)"
  echo "rustc=$(rustc --version 2>/dev/null || echo unknown)"
  echo "glibc_needed=GLIBC_$glibc_max"
  echo "glibc_of_build_host=$(getconf GNU_LIBC_VERSION 2>/dev/null || echo unknown)"
  echo "vulkan_loader_from=$loader"
  echo "size_brittle=$(size_of "$pack/brittle")"
  echo "size_gpu_parity=$(size_of "$pack/gpu_parity")"
  echo "size_gpu_fcc=$(size_of "$pack/gpu_fcc")"
  echo "size_gpu_windows=$(size_of "$pack/gpu_windows")"
  echo "size_gpu_fcc_windows=$(size_of "$pack/gpu_fcc_windows")"
  echo "size_libvulkan=$(size_of "$pack/lib/libvulkan.so.1")"
  echo "size_total=$total"
  sed 's/^\([0-9a-f]*\)  \(.*\)$/sha256_\2=\1/' "$pack/SHA256SUMS"
} >"$pack/MANIFEST"

tree_bytes="$( (git ls-files -z --cached --others --exclude-standard 2>/dev/null || true) |
  xargs -0 -r stat -c %s 2>/dev/null | awk '{ s += $1 } END { print s + 0 }')"
mib() { awk -v b="$1" 'BEGIN { printf "%.1f MiB", b / 1048576 }'; }
cat "$pack/MANIFEST" >&2
echo "gpu-pack: $pack is $(mib "$total"); with the working tree ($(mib "$tree_bytes")) $(mib $((total + tree_bytes))) to send" >&2
if [ "$total" -gt "$limit" ]; then
  die "the pack is $(mib "$total"), over the 60 MiB limit"
fi
if [ $((total + tree_bytes)) -gt $((64 * 1024 * 1024)) ]; then
  echo "gpu-pack: warning: pack and working tree together are over 64 MiB" >&2
fi
echo "gpu-pack: done; send the working tree with target/gpu-pack, then run bench/gpu-check.sh OUTDIR there" >&2
