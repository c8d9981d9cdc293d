#!/usr/bin/env bash
# One-shot check of brittle's GPU engine on a machine with a real GPU, no Rust toolchain
# and no network. Runs the prebuilt pack of bench/gpu-pack.sh (target/gpu-pack/, or
# $BRITTLE_PACK) from the repository root and writes into OUTDIR, step by step as each
# finishes (a cut-off leaves the steps done so far, and report.md covering them):
#
#   setup.txt        machine, pack, Vulkan loader and driver (ICD) used
#   nvidia-smi.txt   `nvidia-smi` (if present); info.txt: `brittle info`
#   steps.tsv        one line per step: name, status, exit code, wall seconds, timeout
#   NN-STEP.log      each step's output
#   bench.json       the bench table (`brittle bench --json`)
#   fcc-bench.json   the 3D engine's bench (`brittle bench --fcc`)
#   report.md        a markdown section ready for bench/RESULTS.md ("Real GPUs")
#
# Steps: parity (the GPU parity tests on this adapter, 2D and FCC), bench (CPU rows and GPU rows for
# 1 to 1024 replicas), ensemble-gpu / ensemble-cpu (the 188-seed reference ensemble),
# fcc-gpu / fcc-cpu (one 3D run on each engine; their timeseries.csv and crack.png are
# compared), fcc-bench (`brittle bench --fcc`, CPU and GPU rows), kernels (per-kernel
# times from timestamp queries), paper-gpu / paper-cpu (`brittle paper`; their
# conditions.csv are compared). The whole run takes at most
# GPU_CHECK_BUDGET seconds (240); every step has its own timeout, capped by what is left.
# One failing step does not stop the others. Exit status: 0 if every step ran and
# passed, 1 otherwise (the report says which).
#
# Sizes (environment; defaults are for a real GPU):
#   GPU_CHECK_BUDGET=240           seconds for the whole run
#   GPU_CHECK_STEPS=5000           steps per run in the bench (CPU and GPU rows)
#   GPU_CHECK_REPLICAS=1,4,16,64,256,1024   GPU rows of the bench
#   GPU_CHECK_CPU_ENSEMBLE=16      runs in the bench's CPU ensemble rows
#   GPU_CHECK_CPU_BENCH=1          0: no CPU rows in the bench
#   GPU_CHECK_SEEDS=188            seeds of the reference ensemble
#   GPU_CHECK_ENSEMBLE_STEPS=5000  steps per run of the ensemble
#   GPU_CHECK_KT_STEPS=500 GPU_CHECK_KT_REPLICAS=256   the per-kernel-times bench
#   GPU_CHECK_QUICK=1              `brittle paper --quick` instead of the full study
#   GPU_CHECK_FCC=40               the 3D block's side (N x N x 30 layers) and the bench's N
#   GPU_CHECK_FCC_REPLICAS=16      replicas of that block in the 3D bench's GPU batch row
#   GPU_CHECK_TIMEOUT_<STEP>=S     a step's own timeout (STEP: PARITY, BENCH, ENSEMBLE_GPU,
#                                  ENSEMBLE_CPU, FCC_GPU, FCC_CPU, FCC_BENCH, KERNELS,
#                                  PAPER_GPU, PAPER_CPU)
#   GPU_CHECK_SKIP=a,b             steps not to run (names as above, lower case)
#   GPU_CHECK_ADAPTER=NAME         --adapter for brittle's GPU commands
#   GPU_CHECK_LOADER=auto|system|packed   Vulkan loader (auto: the system's if present)
#   GPU_CHECK_SCRATCH=DIR          where study and paper outputs go (default: a temporary
#                                  folder, removed at the end; their conditions.csv are
#                                  copied to OUTDIR)
set -uo pipefail # not -e: a failing step is recorded and the next one runs

usage() {
  echo "usage: bench/gpu-check.sh OUTDIR   (see the comment at the top for the settings)" >&2
  exit 2
}
[ $# -eq 1 ] || usage
case "$1" in -h | --help) usage ;; esac

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo" || exit 1
mkdir -p "$1" || exit 1
out="$(cd "$1" && pwd)"
pack="${BRITTLE_PACK:-$repo/target/gpu-pack}"
pack="$(cd "$pack" 2>/dev/null && pwd || echo "$pack")"

budget="${GPU_CHECK_BUDGET:-240}"
steps="${GPU_CHECK_STEPS:-5000}"
replicas="${GPU_CHECK_REPLICAS:-1,4,16,64,256,1024}"
cpu_ensemble="${GPU_CHECK_CPU_ENSEMBLE:-16}"
cpu_bench="${GPU_CHECK_CPU_BENCH:-1}"
seeds="${GPU_CHECK_SEEDS:-188}"
ensemble_steps="${GPU_CHECK_ENSEMBLE_STEPS:-5000}"
kt_steps="${GPU_CHECK_KT_STEPS:-500}"
kt_replicas="${GPU_CHECK_KT_REPLICAS:-256}"
quick="${GPU_CHECK_QUICK:-0}"
fcc_n="${GPU_CHECK_FCC:-40}"
fcc_replicas="${GPU_CHECK_FCC_REPLICAS:-16}"
skip=",${GPU_CHECK_SKIP:-},"
loader_choice="${GPU_CHECK_LOADER:-auto}"
adapter_args=() # expanded with ${a[@]+"${a[@]}"}: an empty array is "unbound" to bash < 4.4
if [ -n "${GPU_CHECK_ADAPTER:-}" ]; then
  adapter_args=(--adapter "$GPU_CHECK_ADAPTER")
fi

start_epoch="$(date +%s)"
deadline=$((start_epoch + budget))
reserve=8   # seconds kept at the end: a timed-out step's kill grace (5 s) and the report
min_step=5  # a step with less time than this left is skipped

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
log() { echo "gpu-check: $*" >&2; }

: >"$out/steps.tsv"
printf 'step\tstatus\texit\tseconds\ttimeout\n' >>"$out/steps.tsv"

# ---------------------------------------------------------------------------------------
# Setup: scratch, runtime dir, binaries, Vulkan loader and driver.
# ---------------------------------------------------------------------------------------
scratch="${GPU_CHECK_SCRATCH:-}"
remove_scratch=0
if [ -z "$scratch" ]; then
  scratch="$(mktemp -d "${TMPDIR:-/tmp}/brittle-gpu-check.XXXXXX")"
  remove_scratch=1
fi
mkdir -p "$scratch"
XDG_RUNTIME_DIR="$(mktemp -d "${TMPDIR:-/tmp}/brittle-xdg.XXXXXX")"
chmod 700 "$XDG_RUNTIME_DIR"
export XDG_RUNTIME_DIR WGPU_BACKEND=vulkan
export RUST_BACKTRACE="${RUST_BACKTRACE:-1}"

setup="$out/setup.txt"
: >"$setup"
note() { echo "$*" >>"$setup"; }

note "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
note "host: $(uname -srm)"
# shellcheck disable=SC1091
os="$(. /etc/os-release 2>/dev/null && echo "${PRETTY_NAME:-}")"
note "os: ${os:-unknown}"
cpu_model="$(awk -F': *' '/^model name/ { print $2; exit }' /proc/cpuinfo 2>/dev/null)"
cores="$(nproc 2>/dev/null || echo '?')"
note "cpu: ${cpu_model:-unknown}, $cores cores"
glibc_here="$(getconf GNU_LIBC_VERSION 2>/dev/null | awk '{ print $2 }')"
note "glibc: ${glibc_here:-unknown}"
note "repository: $repo"
note "pack: $pack"
note "budget: $budget s; steps $steps; replicas $replicas; seeds $seeds x $ensemble_steps steps; paper $([ "$quick" = 1 ] && echo --quick || echo full)"

pack_ok=1
if [ ! -d "$pack" ] || [ ! -e "$pack/brittle" ]; then
  note "pack: MISSING (run bench/gpu-pack.sh on a machine with a Rust toolchain and send target/gpu-pack)"
  pack_ok=0
fi
glibc_needed=""
pack_commit="unknown"
pack_built="unknown"
if [ -f "$pack/MANIFEST" ]; then
  glibc_needed="$(sed -n 's/^glibc_needed=GLIBC_//p' "$pack/MANIFEST")"
  pack_commit="$(sed -n 's/^commit=//p' "$pack/MANIFEST")"
  pack_built="$(sed -n 's/^built=//p' "$pack/MANIFEST")"
  note "pack manifest:"
  sed 's/^/    /' "$pack/MANIFEST" >>"$setup"
fi
if [ -f "$pack/SHA256SUMS" ] && command -v sha256sum >/dev/null 2>&1; then
  if (cd "$pack" && sha256sum -c --quiet SHA256SUMS) >>"$setup" 2>&1; then
    note "pack checksums: OK"
  else
    note "pack checksums: MISMATCH (the pack was damaged in transfer)"
  fi
fi
glibc_warning=""
if [ -n "$glibc_needed" ] && [ -n "$glibc_here" ]; then
  lowest="$(printf '%s\n%s\n' "$glibc_needed" "$glibc_here" | sort -V | head -n 1)"
  if [ "$lowest" != "$glibc_needed" ]; then
    glibc_warning="the binaries need GLIBC_$glibc_needed but this machine has glibc $glibc_here: they will not start"
    note "WARNING: $glibc_warning"
  fi
fi

# The binaries must be executable; a transfer may drop the mode bits.
bin_dir="$pack"
if [ "$pack_ok" = 1 ] && { [ ! -x "$pack/brittle" ] || [ ! -x "$pack/gpu_parity" ] ||
  { [ -e "$pack/gpu_fcc" ] && [ ! -x "$pack/gpu_fcc" ]; } ||
  { [ -e "$pack/gpu_windows" ] && [ ! -x "$pack/gpu_windows" ]; } ||
  { [ -e "$pack/gpu_fcc_windows" ] && [ ! -x "$pack/gpu_fcc_windows" ]; }; }; then
  bin_dir="$scratch/bin"
  mkdir -p "$bin_dir"
  cp "$pack/brittle" "$pack/gpu_parity" "$bin_dir/" 2>/dev/null
  for t in gpu_fcc gpu_windows gpu_fcc_windows; do
    [ -e "$pack/$t" ] && cp "$pack/$t" "$bin_dir/" 2>/dev/null && chmod 755 "$bin_dir/$t" 2>/dev/null
  done
  chmod 755 "$bin_dir/brittle" "$bin_dir/gpu_parity" 2>/dev/null
  note "binaries were not executable; copied to $bin_dir"
fi
brittle="$bin_dir/brittle"
parity="$bin_dir/gpu_parity"
parity_fcc="$bin_dir/gpu_fcc"
parity_windows="$bin_dir/gpu_windows"
parity_fcc_windows="$bin_dir/gpu_fcc_windows"

# Vulkan loader: the system's if it has one, else the packed one.
ldconfig_bin="$(command -v ldconfig 2>/dev/null || echo /sbin/ldconfig)"
system_loader() {
  if [ -x "$ldconfig_bin" ] && "$ldconfig_bin" -p 2>/dev/null | grep -q 'libvulkan\.so\.1 '; then
    "$ldconfig_bin" -p 2>/dev/null | awk '/libvulkan\.so\.1 / { print $NF; exit }'
    return 0
  fi
  local d
  for d in /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu /usr/lib64 /lib64 /usr/lib /usr/local/lib; do
    if [ -e "$d/libvulkan.so.1" ]; then
      echo "$d/libvulkan.so.1"
      return 0
    fi
  done
  return 1
}
loader_used=""
sys_loader="$(system_loader)" || sys_loader=""
if [ "$loader_choice" != packed ] && [ -n "$sys_loader" ]; then
  loader_used="system ($sys_loader)"
elif [ -e "$pack/lib/libvulkan.so.1" ]; then
  export LD_LIBRARY_PATH="$pack/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  loader_used="packed ($pack/lib/libvulkan.so.1, via LD_LIBRARY_PATH)"
else
  loader_used="none (no system loader and none in the pack)"
fi
note "vulkan loader: $loader_used"

# Vulkan driver (ICD) for an NVIDIA GPU: use the driver's own json if there is one, else
# write one for the driver's libGLX_nvidia.so.0 (containers often mount the driver's
# libraries without its json).
icd_dirs=()
IFS=: read -r -a icd_roots <<<"${XDG_CONFIG_DIRS:-/etc/xdg}:/etc:${XDG_DATA_DIRS:-/usr/local/share:/usr/share}:/usr/local/share:/usr/share"
for d in "${icd_roots[@]}"; do
  [ -n "$d" ] && icd_dirs+=("$d/vulkan/icd.d")
done
icd_note="system ICDs"
nvidia_present=0
if [ -e /proc/driver/nvidia/version ] || command -v nvidia-smi >/dev/null 2>&1; then
  nvidia_present=1
fi
if [ -n "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ]; then
  icd_note="from the environment: ${VK_DRIVER_FILES:-$VK_ICD_FILENAMES}"
elif [ "$nvidia_present" = 1 ]; then
  nvidia_json=""
  for d in "${icd_dirs[@]}"; do
    for f in "$d"/*.json; do
      [ -f "$f" ] || continue
      if grep -qi 'nvidia' "$f"; then
        nvidia_json="$f"
        break 2
      fi
    done
  done
  if [ -n "$nvidia_json" ]; then
    icd_note="NVIDIA ICD json present: $nvidia_json"
  else
    glx="${GPU_CHECK_NVIDIA_GLX:-}"
    if [ -z "$glx" ] && [ -x "$ldconfig_bin" ]; then
      glx="$("$ldconfig_bin" -p 2>/dev/null | awk '/libGLX_nvidia\.so\.0 .*x86-64/ { print $NF; exit }')"
    fi
    if [ -z "$glx" ]; then
      for d in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/nvidia/lib64 /usr/local/nvidia/lib \
        /usr/lib/nvidia /run/nvidia/driver/usr/lib/x86_64-linux-gnu /run/nvidia/driver/usr/lib64; do
        if [ -e "$d/libGLX_nvidia.so.0" ]; then
          glx="$d/libGLX_nvidia.so.0"
          break
        fi
      done
    fi
    if [ -z "$glx" ]; then
      local_roots=()
      for d in /usr /lib /lib64 /lib32 /opt /run/nvidia /var/lib/nvidia; do
        [ -d "$d" ] && local_roots+=("$d")
      done
      glx="$(timeout 15 find "${local_roots[@]}" -name 'libGLX_nvidia.so.0' 2>/dev/null | head -n 1)"
    fi
    if [ -n "$glx" ]; then
      icd_json="$out/nvidia_icd.json"
      cat >"$icd_json" <<EOF
{
    "file_format_version": "1.0.0",
    "ICD": {
        "library_path": "$glx",
        "api_version": "1.3.0"
    }
}
EOF
      export VK_ICD_FILENAMES="$icd_json" VK_DRIVER_FILES="$icd_json"
      icd_note="no NVIDIA ICD json found; wrote $icd_json for $glx (VK_ICD_FILENAMES, VK_DRIVER_FILES)"
    else
      icd_note="no NVIDIA ICD json and no libGLX_nvidia.so.0 (the driver's Vulkan part): Vulkan cannot reach the GPU; in a container, NVIDIA_DRIVER_CAPABILITIES must include graphics (or be all)"
    fi
  fi
fi
note "vulkan driver: $icd_note"

nvsmi_name=""
nvsmi_driver=""
if command -v nvidia-smi >/dev/null 2>&1; then
  timeout 20 nvidia-smi >"$out/nvidia-smi.txt" 2>&1
  q="$(timeout 20 nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null | head -n 1)"
  nvsmi_name="$(echo "$q" | awk -F', ' '{ print $1 }')"
  nvsmi_driver="$(echo "$q" | awk -F', ' '{ print $2 }')"
  note "nvidia-smi: $q"
else
  echo "nvidia-smi: not present" >"$out/nvidia-smi.txt"
fi
if [ "$pack_ok" = 1 ]; then
  # LD_DEBUG=libs shows which Vulkan loader and driver libraries were really opened.
  LD_DEBUG=libs timeout 30 "$brittle" info >"$out/info.txt" 2>"$scratch/info.stderr"
  info_rc=$?
  grep -v -E '^ *[0-9]+:' "$scratch/info.stderr" >>"$out/info.txt"
  [ "$info_rc" = 0 ] || echo "(brittle info exited $info_rc)" >>"$out/info.txt"
  sed -n 's/^ *[0-9]*:[[:space:]]*calling init: //p' "$scratch/info.stderr" |
    grep -E 'vulkan|nvidia|lvp|GLX' | awk '!seen[$0]++' | sed 's/^/vulkan library opened: /' >>"$setup"
else
  echo "(no pack)" >"$out/info.txt"
fi
# The adapter the GPU engine opens by default is the first listed in preference order;
# `brittle info` lists them all; the bench names the one it used.
info_first="$(sed -n 's/^\[0\] //p' "$out/info.txt" | head -n 1)"
adapter_warning=""
if [ "$nvidia_present" = 1 ] && ! grep -qE '^\[[0-9]+\] .*(NVIDIA|DiscreteGpu|IntegratedGpu)' "$out/info.txt"; then
  adapter_warning="an NVIDIA GPU is present but Vulkan offers no hardware adapter (see the Vulkan driver line): GPU figures below are not the card's"
  note "WARNING: $adapter_warning"
fi

# ---------------------------------------------------------------------------------------
# Steps.
# ---------------------------------------------------------------------------------------
step_no=0
declare -A status secs timeout_of
order=(parity bench ensemble-gpu ensemble-cpu fcc-gpu fcc-cpu fcc-bench kernels paper-gpu paper-cpu)
declare -A default_timeout=(
  [parity]=75 [bench]=90 [ensemble-gpu]=40 [ensemble-cpu]=45 [fcc-gpu]=30 [fcc-cpu]=30
  [fcc-bench]=60 [kernels]=30 [paper-gpu]=90 [paper-cpu]=90
)
child=""
current=""
current_t0=""

# shellcheck disable=SC2317 # called by the trap
on_signal() {
  log "interrupted; writing the report of the steps done so far"
  if [ -n "$child" ]; then
    kill -TERM "$child" 2>/dev/null
    wait "$child" 2>/dev/null
    record "$current" interrupted - "$(elapsed "$current_t0" "$(now)")" -
  fi
  write_report
  [ "$remove_scratch" = 1 ] && rm -rf "$scratch"
  rm -rf "$XDG_RUNTIME_DIR"
  exit 130
}
trap on_signal TERM INT HUP

# run_step NAME COMMAND...: runs COMMAND with the step's timeout (capped by the budget),
# output in NN-NAME.log; records status, exit code and wall time, then rewrites report.md.
run_step() {
  local name="$1"
  shift
  local var="GPU_CHECK_TIMEOUT_${name^^}"
  var="${var//-/_}"
  local limit="${!var:-${default_timeout[$name]}}"
  local left=$((deadline - $(date +%s) - reserve))
  step_no=$((step_no + 1))
  local logf
  logf="$out/$(printf '%02d' "$step_no")-$name.log"
  if [[ "$skip" == *",$name,"* ]]; then
    record "$name" skipped - - -
    return 0
  fi
  if [ "$pack_ok" != 1 ]; then
    record "$name" "not run (no pack)" - - -
    return 0
  fi
  if [ "$left" -lt "$min_step" ]; then
    record "$name" "not run (out of time)" - - -
    return 0
  fi
  [ "$limit" -gt "$left" ] && limit="$left"
  log "$name (timeout $limit s): $*"
  {
    echo "\$ $*"
    echo "(timeout $limit s)"
  } >"$logf"
  local t0 t1 rc
  t0="$(now)"
  current="$name"
  current_t0="$t0"
  timeout -k 5 "$limit" "$@" >>"$logf" 2>&1 </dev/null &
  child=$!
  wait "$child"
  rc=$?
  child=""
  t1="$(now)"
  local s
  s="$(elapsed "$t0" "$t1")"
  local st="passed"
  if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
    st="timed out"
  elif [ "$name" = kernels ] && [ "$rc" = 2 ] && grep -qE "unexpected argument '--kernel-times'|unrecognized.*--kernel-times" "$logf"; then
    st="no flag yet" # brittle's clap refuses --kernel-times: the flag is not in this build
  elif [ "$rc" != 0 ]; then
    st="failed"
  elif [ "$name" = kernels ] && grep -q 'TIMESTAMP_QUERY not offered' "$logf"; then
    st="not offered"
  fi
  record "$name" "$st" "$rc" "$s" "$limit"
  return 0
}

# The log of step NAME (empty if it has none).
step_log() {
  local f
  for f in "$out"/[0-9][0-9]-"$1".log; do
    [ -f "$f" ] && echo "$f" && return 0
  done
  return 0
}

record() {
  status[$1]="$2"
  secs[$1]="$4"
  timeout_of[$1]="$5"
  printf '%s\t%s\t%s\t%s\t%s\n' "$1" "$2" "$3" "$4" "$5" >>"$out/steps.tsv"
  if [ "$4" = - ]; then log "$1: $2"; else log "$1: $2 ($4 s)"; fi
  write_report
}

# a. GPU parity tests on this adapter: 2D, then FCC, then 2D samples and FCC blocks in
# windows (a pack of before 2026-12-24 has only the 2D ones, one of before its second
# session no windows, one of before its seventh no FCC windows).
step_parity() {
  local bins=("$parity")
  for t in "$parity_fcc" "$parity_windows" "$parity_fcc_windows"; do
    [ -x "$t" ] && bins+=("$t")
  done
  run_step parity env BRITTLE_REQUIRE_GPU=1 bash -c 'for b in "$@"; do "$b" || exit 1; done' parity "${bins[@]}"
}

# b. The bench: CPU rows, then GPU rows for each replica count.
step_bench() {
  local engine=gpu
  [ "$cpu_bench" = 1 ] && engine=all
  run_step bench "$brittle" bench --engine "$engine" --steps "$steps" --gpu-steps "$steps" \
    --ensemble "$cpu_ensemble" --replicas "$replicas" ${adapter_args[@]+"${adapter_args[@]}"} --json "$out/bench.json"
}

# c. The 188-seed reference ensemble of the source study (1 % microcracks, F_max 0.375 N,
# study seed 2024: run seeds derive from the study seed and the condition's settings, so
# these are the paper's runs), on the GPU and on the CPU with all cores.
ensemble_file="$scratch/reference-ensemble.json"
write_ensemble_file() {
  local base='{}'
  if [ "$ensemble_steps" != 5000 ]; then
    base="{\"run\": {\"steps\": $ensemble_steps}}"
  fi
  cat >"$ensemble_file" <<EOF
{
  "name": "reference ensemble: 1 % microcracks, F_max 0.375 N ($seeds seeds)",
  "base": $base,
  "conditions": [
    {"microstructure.microcracks.fraction": 0.01, "impact.f_max": 0.375, "seeds": $seeds}
  ],
  "seed": "2024"
}
EOF
  cp "$ensemble_file" "$out/reference-ensemble.json"
}
step_ensemble() {
  local engine="$1"
  local dir="$scratch/ensemble-$engine"
  rm -rf "$dir"
  if [ "$engine" = gpu ]; then
    run_step ensemble-gpu "$brittle" study "$ensemble_file" --out "$dir" --engine gpu ${adapter_args[@]+"${adapter_args[@]}"}
  else
    run_step ensemble-cpu "$brittle" study "$ensemble_file" --out "$dir" --engine cpu --threads 0
  fi
  [ -f "$dir/conditions.csv" ] && cp "$dir/conditions.csv" "$out/ensemble-$engine.conditions.csv"
  return 0
}

# f. The 3D (FCC) engine: one run on the GPU and on the CPU (their outputs compared in
# the report), then `brittle bench --fcc` with its GPU row.
fcc_config="$scratch/fcc.json"
step_fcc() {
  local engine="$1"
  local dir="$scratch/fcc-$engine"
  rm -rf "$dir"
  printf '%s\n' "{\"lattice\": {\"kind\": \"fcc\", \"nx\": $fcc_n, \"ny\": $fcc_n, \"nz\": 30}," \
    " \"impact\": {\"f_max\": 0.375, \"radius\": 5}, \"run\": {\"steps\": 1500}," \
    " \"microstructure\": {\"microcracks\": {\"fraction\": 0.02}}}" >"$fcc_config"
  if [ "$engine" = gpu ]; then
    run_step fcc-gpu "$brittle" run --config "$fcc_config" --out "$dir" --engine gpu ${adapter_args[@]+"${adapter_args[@]}"}
  else
    run_step fcc-cpu "$brittle" run --config "$fcc_config" --out "$dir" --engine cpu --threads 0
  fi
  local f
  for f in timeseries.csv crack.png summary.json; do
    [ -f "$dir/$f" ] && mkdir -p "$out/fcc-$engine" && cp "$dir/$f" "$out/fcc-$engine/$f"
  done
  return 0
}
step_fcc_bench() {
  run_step fcc-bench "$brittle" bench --fcc "$fcc_n" --fcc-steps 500 --engine all --fcc-replicas "$fcc_replicas" \
    ${adapter_args[@]+"${adapter_args[@]}"} --json "$out/fcc-bench.json"
}

# e. Per-kernel times from timestamp queries (a flag added with issue 10's GPU work).
step_kernels() {
  run_step kernels "$brittle" bench --engine gpu --kernel-times --gpu-steps "$kt_steps" \
    --replicas "$kt_replicas" ${adapter_args[@]+"${adapter_args[@]}"}
}

# d. `brittle paper` on the GPU and on the CPU (all cores).
step_paper() {
  local engine="$1"
  local dir="$scratch/paper-$engine"
  local q=()
  [ "$quick" = 1 ] && q=(--quick)
  rm -rf "$dir"
  if [ "$engine" = gpu ]; then
    run_step paper-gpu "$brittle" paper --engine gpu ${adapter_args[@]+"${adapter_args[@]}"} --out "$dir" ${q[@]+"${q[@]}"}
  else
    run_step paper-cpu "$brittle" paper --out "$dir" --threads 0 ${q[@]+"${q[@]}"}
  fi
  local sub
  for sub in microcracks polycrystals; do
    [ -f "$dir/$sub/conditions.csv" ] && mkdir -p "$out/paper-$engine/$sub" &&
      cp "$dir/$sub/conditions.csv" "$out/paper-$engine/$sub/conditions.csv"
  done
  [ -f "$dir/report.md" ] && cp "$dir/report.md" "$out/paper-$engine/report.md"
  return 0
}

# ---------------------------------------------------------------------------------------
# The report.
# ---------------------------------------------------------------------------------------
fmt_s() {
  # seconds as "12.3 s" or "2 min 04 s"
  awk -v s="$1" 'BEGIN { if (s == "" || s == "-") { print "-"; exit }
    if (s < 60) printf "%.1f s", s; else printf "%d min %02d s", int(s / 60), int(s) % 60 }'
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a > 0 && b > 0) printf "%.2f", a / b; else print "-" }'; }

step_detail() {
  local name="$1" logf
  logf="$(step_log "$name")"
  [ -n "$logf" ] || return 0
  case "$name" in
    parity)
      if grep -qE '^test result:' "$logf"; then
        grep -E '^test result:' "$logf" | sed 's/^test result: //; s/; finished in.*//' |
          awk '{ r[NR] = $0 } END { if (NR == 2) print "2D: " r[1] "; fcc: " r[2]; else print r[NR] }'
      else
        echo "$(grep -cE '^test .* ok$' "$logf") ok, $(grep -cE '^test .* FAILED$' "$logf") failed before it stopped"
      fi
      grep -E '^test .* FAILED$' "$logf" | sed 's/^test \(.*\) \.\.\. FAILED$/FAILED: \1/' | paste -sd ' ' -
      ;;
    kernels)
      case "${status[kernels]:-}" in
        "not offered") grep -m1 'TIMESTAMP_QUERY not offered' "$logf" | cut -c1-160 ;;
        "no flag yet") echo "\`brittle bench --kernel-times\` is not in this build yet" ;;
        failed | "timed out") grep -m1 '^error' "$logf" | cut -c1-160 ;;
      esac
      ;;
    *)
      grep -m1 '^error' "$logf" | cut -c1-160
      ;;
  esac
}

# Condition tables of two runs: "identical", "differ", or "-" when one is missing.
compare() {
  if [ -f "$1" ] && [ -f "$2" ]; then
    if cmp -s "$1" "$2"; then echo identical; else echo differ; fi
  else
    echo "-"
  fi
}

write_report() {
  local r="$out/report.md.tmp"
  local adapter gpu_label
  local blog klog
  blog="$(step_log bench)"
  klog="$(step_log kernels)"
  adapter=""
  [ -n "$blog" ] && adapter="$(sed -n 's/^gpu rows: .* steps per run on //p' "$blog" | head -n 1)"
  gpu_label="${nvsmi_name:-${adapter:-${info_first:-unknown GPU}}}"
  {
    echo "### $gpu_label ($(date -u +%Y-%m-%d))"
    echo
    echo "\`bench/gpu-check.sh\` (pack of commit ${pack_commit:0:12}, built $pack_built), $(date -u +%H:%M) UTC."
    echo
    echo "- **GPU**: ${nvsmi_name:-"(no nvidia-smi)"}${nvsmi_driver:+, driver $nvsmi_driver}"
    echo "- **Adapter used**: ${adapter:-${info_first:-none found}}"
    echo "- **brittle info**: $(awk '/^\[[0-9]+\] / { printf "%s%s", sep, $0; sep = "; " } END { if (sep == "") { getline l < FILENAME; printf "%s", l } }' "$out/info.txt" 2>/dev/null)"
    echo "- **CPU**: ${cpu_model:-unknown}, $cores cores; ${os:-unknown OS}, glibc ${glibc_here:-unknown}"
    echo "- **Vulkan**: loader $loader_used; driver: $icd_note"
    [ -n "$glibc_warning" ] && echo "- **WARNING**: $glibc_warning"
    [ -n "$adapter_warning" ] && echo "- **WARNING**: $adapter_warning"
    echo "- **Sizes**: bench $steps steps, replicas $replicas; ensemble $seeds seeds x $ensemble_steps steps; paper $([ "$quick" = 1 ] && echo "--quick" || echo "full"); budget $budget s"
    echo
    echo "| step | status | wall time | timeout | detail |"
    echo "|---|---|---|---|---|"
    local n
    for n in "${order[@]}"; do
      echo "| $n | ${status[$n]:-not run yet} | $(fmt_s "${secs[$n]:-}") | ${timeout_of[$n]:--}$([ -n "${timeout_of[$n]:-}" ] && [ "${timeout_of[$n]}" != - ] && echo " s") | $(step_detail "$n") |"
    done
    echo

    # Bench table.
    if [ -n "$blog" ] && grep -qE '^(cpu|gpu) +f(32|64) ' "$blog"; then
      local cpu_ref
      cpu_ref="$(awk '$1 == "cpu" && $2 == "f32" && $4 != "-" { if ($4 + 0 >= t) { t = $4 + 0; p = $6 } } END { print p }' "$blog")"
      echo "#### \`brittle bench --engine $([ "$cpu_bench" = 1 ] && echo all || echo gpu) --steps $steps --gpu-steps $steps --replicas $replicas\`"
      echo
      echo "| engine | precision | runs | threads | steps per run | seconds | particle-steps/s | GPU/CPU |"
      echo "|---|---|---|---|---|---|---|---|"
      awk -v steps="$steps" -v ref="$cpu_ref" '
        $1 ~ /^(cpu|gpu)$/ && $2 ~ /^f(32|64)$/ && NF == 6 {
          eng = $1; r = "-"
          if (eng == "gpu" && ref > 0) r = sprintf("%.2f", $6 / ref)
          printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", eng, $2, $3, $4, steps, $5, $6, r
        }' "$blog"
      echo
      if [ -n "$cpu_ref" ]; then
        echo "GPU/CPU: GPU particle-steps/s over the CPU's f32 ensemble on all $cores threads ($cpu_ref)."
      else
        echo "GPU/CPU: no CPU rows to compare with."
      fi
      echo
    fi

    # Ensemble.
    echo "#### Reference ensemble ($seeds seeds, 1 % microcracks, F_max 0.375 N, $ensemble_steps steps)"
    echo
    echo "| engine | command | wall time |"
    echo "|---|---|---|"
    echo "| gpu | \`brittle study reference-ensemble.json --engine gpu\` | $(fmt_s "${secs[ensemble-gpu]:-}") (${status[ensemble-gpu]:-not run}) |"
    echo "| cpu, $cores threads | \`brittle study reference-ensemble.json --threads 0\` | $(fmt_s "${secs[ensemble-cpu]:-}") (${status[ensemble-cpu]:-not run}) |"
    echo
    if [ "${status[ensemble-gpu]:-}" = passed ] && [ "${status[ensemble-cpu]:-}" = passed ]; then
      echo "Wall time GPU/CPU: $(ratio "${secs[ensemble-gpu]}" "${secs[ensemble-cpu]}") (GPU speed-up $(ratio "${secs[ensemble-cpu]}" "${secs[ensemble-gpu]}")x); \`conditions.csv\` GPU vs CPU: $(compare "$out/ensemble-gpu.conditions.csv" "$out/ensemble-cpu.conditions.csv")."
      echo
    fi

    # The 3D engine.
    echo "#### 3D (FCC): a ${fcc_n} x ${fcc_n} x 30 block on each engine; \`brittle bench --fcc $fcc_n --fcc-steps 500 --engine all --fcc-replicas $fcc_replicas\` (its GPU rows: one replica, and $fcc_replicas in one batch)"
    echo
    echo "| run | wall time |"
    echo "|---|---|"
    echo "| \`brittle run --engine gpu\` | $(fmt_s "${secs[fcc-gpu]:-}") (${status[fcc-gpu]:-not run}) |"
    echo "| \`brittle run --engine cpu --threads 0\` | $(fmt_s "${secs[fcc-cpu]:-}") (${status[fcc-cpu]:-not run}) |"
    echo
    if [ "${status[fcc-gpu]:-}" = passed ] && [ "${status[fcc-cpu]:-}" = passed ]; then
      echo "GPU vs CPU (bit for bit on lavapipe): \`timeseries.csv\` $(compare "$out/fcc-gpu/timeseries.csv" "$out/fcc-cpu/timeseries.csv"), \`crack.png\` $(compare "$out/fcc-gpu/crack.png" "$out/fcc-cpu/crack.png")."
      echo
    fi
    local flog
    flog="$(step_log fcc-bench)"
    if [ -n "$flog" ] && grep -qE '^(cpu|gpu)' "$flog"; then
      echo '```'
      grep -E '^(engine|cpu|gpu)' "$flog"
      echo '```'
      echo
    fi

    # Kernel times.
    echo "#### Per-kernel times (\`brittle bench --engine gpu --kernel-times --gpu-steps $kt_steps --replicas $kt_replicas\`)"
    echo
    if [ -z "$klog" ]; then
      echo "${status[kernels]:-not run yet}."
    elif [ "${status[kernels]:-}" = "no flag yet" ]; then
      echo "Not measured: this build of brittle has no \`--kernel-times\` flag yet."
    else
      echo '```'
      sed -n '3,$p' "$klog" | grep -v '^$' | tail -n 40
      echo '```'
    fi
    echo

    # Paper.
    local pq=""
    [ "$quick" = 1 ] && pq=" --quick"
    echo "#### \`brittle paper$pq\`"
    echo
    echo "| command | wall time |"
    echo "|---|---|"
    echo "| \`brittle paper$pq --engine gpu\` | $(fmt_s "${secs[paper-gpu]:-}") (${status[paper-gpu]:-not run}) |"
    echo "| \`brittle paper$pq\` (CPU, $cores threads) | $(fmt_s "${secs[paper-cpu]:-}") (${status[paper-cpu]:-not run}) |"
    echo
    if [ "${status[paper-gpu]:-}" = passed ] && [ "${status[paper-cpu]:-}" = passed ]; then
      echo "Wall time GPU/CPU: $(ratio "${secs[paper-gpu]}" "${secs[paper-cpu]}") (GPU speed-up $(ratio "${secs[paper-cpu]}" "${secs[paper-gpu]}")x); \`conditions.csv\` GPU vs CPU: microcracks $(compare "$out/paper-gpu/microcracks/conditions.csv" "$out/paper-cpu/microcracks/conditions.csv"), polycrystals $(compare "$out/paper-gpu/polycrystals/conditions.csv" "$out/paper-cpu/polycrystals/conditions.csv")."
      echo
    fi
  } >"$r"
  mv -f "$r" "$out/report.md"
}

write_report
write_ensemble_file
step_parity
step_bench
step_ensemble gpu
step_ensemble cpu
step_fcc gpu
step_fcc cpu
step_fcc_bench
step_kernels
step_paper gpu
step_paper cpu

total="$(($(date +%s) - start_epoch))"
echo "total: $total s (budget $budget s)" >>"$setup"
write_report
[ "$remove_scratch" = 1 ] && rm -rf "$scratch"
rm -rf "$XDG_RUNTIME_DIR"
log "done in $total s; report in $out/report.md"
for n in "${order[@]}"; do
  case "${status[$n]:-}" in
    passed | skipped | "not offered" | "no flag yet") ;;
    *) exit 1 ;;
  esac
done
exit 0
