#!/bin/sh
# The particle filter's 2-thread speed-up at 20k particles (issue 6: at least 1.5x), from
# bench_filter's Step benchmark: 10 repetitions each on 1 and on 2 threads, randomly
# interleaved so that a noisy neighbour on the host slows both alike. The speed-up is taken
# from the fastest repetition of each (the least disturbed); the medians are printed too.
# Exits 1 when the speed-up is below the target. Timing: a benchmark, not a test.
#   bench/filter_speedup.sh [BENCH_FILTER] [TARGET]
set -e
B=${1:-build/bin/bench_filter}
TARGET=${2:-1.5}
"$B" --benchmark_filter='Step/n:20000/h:240/threads:[12]$' --benchmark_min_time=0.05 \
  --benchmark_repetitions=10 --benchmark_enable_random_interleaving=true \
  --benchmark_format=csv 2>/dev/null |
  awk -F, -v target="$TARGET" '
    /^"Step\/n:20000\/h:240\/threads:[12]"/ {
      t = ($1 ~ /threads:1"/) ? 1 : 2
      n[t]++; v[t, n[t]] = $3
      if (!(t in best) || $3 < best[t]) best[t] = $3
    }
    function median(t,   i, j, x, m) {
      m = n[t]
      for (i = 1; i <= m; i++) a[i] = v[t, i]
      for (i = 2; i <= m; i++) { x = a[i]; for (j = i - 1; j >= 1 && a[j] > x; j--) a[j + 1] = a[j]; a[j + 1] = x }
      return m % 2 ? a[(m + 1) / 2] : (a[m / 2] + a[m / 2 + 1]) / 2
    }
    END {
      if (n[1] == 0 || n[2] == 0) { print "bench_filter gave no Step/n:20000/h:240 results"; exit 2 }
      s = best[1] / best[2]
      printf "20000 particles, 320x240, %d+%d interleaved runs: fastest 1 thread %.0f us, 2 threads %.0f us, speed-up %.2fx (target %.2fx); medians %.0f / %.0f us (%.2fx)\n",
        n[1], n[2], best[1], best[2], s, target, median(1), median(2), median(1) / median(2)
      exit !(s >= target)
    }'
