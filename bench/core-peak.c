/* What one x86_64 core with AVX-512 can do, for the fraction-of-peak figures in
 * bench/RESULTS.md: its clock (a chain of dependent integer adds, one a cycle), and the
 * throughput of 512-bit f32 adds, multiplies, both mixed, fused multiply-adds and
 * divisions, each over 12 independent registers each (more than latency x pipes needs; 2 x 12 and the constants fit the 32 registers).
 *
 *   cc -O2 -march=x86-64-v4 bench/core-peak.c -o /tmp/core-peak && /tmp/core-peak
 *
 * A measurement of the machine, not part of brittle; run it alone on a quiet core. */
#include <immintrin.h>
#include <stdio.h>
#include <time.h>

#define R 12
static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(void) {
  const long iters = 200000000L;
  long x = 0;
  double t0 = now();
  for (long i = 0; i < iters; i++)
    __asm__ volatile("add $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0" : "+r"(x));
  double ghz = 4.0 * iters / (now() - t0) / 1e9;
  printf("clock            %6.2f GHz (dependent adds)\n", ghz);

  __m512 a[R], m[R];
  const __m512 inc = _mm512_set1_ps(1e-7f), mul = _mm512_set1_ps(0.9999999f);
  const long n = iters / 4;
  float sink = 0;
#define RUN(name, flops_per_op, ops_per_iter, init, body)                                 \
  do {                                                                                   \
    for (int i = 0; i < R; i++) init;                                                    \
    double s = now();                                                                    \
    for (long k = 0; k < n; k++) {                                                       \
      _Pragma("GCC unroll 12") for (int i = 0; i < R; i++) body;                         \
    }                                                                                    \
    double dt = now() - s;                                                               \
    for (int i = 0; i < R; i++) sink += a[i][0] + m[i][0];                               \
    double ops = (double)n * R * (ops_per_iter);                                         \
    printf("%-16s %6.2f per cycle, %6.1f GFLOP/s\n", name, ops / dt / 1e9 / ghz,        \
           ops * 16 * (flops_per_op) / dt / 1e9);                                        \
  } while (0)
  RUN("zmm add", 1, 1, (a[i] = _mm512_set1_ps(i), m[i] = a[i]), a[i] = _mm512_add_ps(a[i], inc));
  RUN("zmm mul", 1, 1, (m[i] = _mm512_set1_ps(1 + i * 1e-3f), a[i] = m[i]),
      m[i] = _mm512_mul_ps(m[i], mul));
  RUN("zmm add + mul", 1, 2, (a[i] = _mm512_set1_ps(i), m[i] = _mm512_set1_ps(1 + i * 1e-3f)),
      (a[i] = _mm512_add_ps(a[i], inc), m[i] = _mm512_mul_ps(m[i], mul)));
  RUN("zmm fma", 2, 1, (a[i] = _mm512_set1_ps(i), m[i] = a[i]),
      a[i] = _mm512_fmadd_ps(a[i], mul, inc));
  RUN("zmm div", 1, 1, (a[i] = _mm512_set1_ps(1e30f + i), m[i] = a[i]),
      a[i] = _mm512_div_ps(a[i], mul));
  printf("(sink %g)\n", sink);
  return 0;
}
