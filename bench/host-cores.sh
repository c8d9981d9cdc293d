#!/usr/bin/env bash
# What two threads can get from this host's cores, apart from brittle: a loop bound by
# the floating-point pipes (10 independent 8-lane FMA chains) and one bound by latency
# (one chain), each on one thread and then on two at once, five times.
# On a KVM guest whose vCPUs share physical cores (or a busy host) the first scales
# below 2. Usage: bench/host-cores.sh (needs gcc with AVX2 and FMA, x86_64).
set -euo pipefail
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/cores.c" <<'C'
#include <immintrin.h>
#include <pthread.h>
#include <stdio.h>
#include <time.h>
static const long N = 100000000L;
static int latency;
static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + t.tv_nsec * 1e-9;
}
static void *work(void *out) {
  __m256 x[10];
  for (int i = 0; i < 10; i++) x[i] = _mm256_set1_ps(1.0f + i * 1e-3f);
  const __m256 m = _mm256_set1_ps(0.9999f), c = _mm256_set1_ps(1e-4f);
  if (latency)
    for (long k = 0; k < N; k++) x[0] = _mm256_fmadd_ps(x[0], m, c);
  else
    for (long k = 0; k < N; k++)
      for (int i = 0; i < 10; i++) x[i] = _mm256_fmadd_ps(x[i], m, c);
  __m256 s = x[0];
  for (int i = 1; i < 10; i++) s = _mm256_add_ps(s, x[i]);
  float o[8];
  _mm256_storeu_ps(o, s);
  *(float *)out = o[0];
  return 0;
}
int main(void) {
  for (latency = 0; latency < 2; latency++)
    for (int rep = 0; rep < 5; rep++) {
      float r[2];
      pthread_t t[2];
      double t0 = now();
      work(&r[0]);
      double one = now() - t0;
      t0 = now();
      for (int i = 0; i < 2; i++) pthread_create(&t[i], 0, work, &r[i]);
      for (int i = 0; i < 2; i++) pthread_join(t[i], 0);
      double two = now() - t0;
      printf("%-14s 1 thread %.3f s, 2 threads %.3f s: 2 threads do %.2fx the work of 1\n",
             latency ? "latency-bound" : "pipe-bound", one, two, 2 * one / two);
    }
  return 0;
}
C
gcc -O3 -mavx2 -mfma "$dir/cores.c" -o "$dir/cores" -lpthread
"$dir/cores"
