#!/bin/sh
# The particle filter's 2-thread speed-up at 20k particles (issue 6: at least 1.5x), from
# bench_filter's Step benchmark: median real time of 5 repetitions on 1 and on 2 threads.
# Exits 1 when the speed-up is below the target. Timing, so run it on an idle machine; it is
# a benchmark, not a test.
#   bench/filter_speedup.sh [BENCH_FILTER] [TARGET]
set -e
B=${1:-build/bin/bench_filter}
TARGET=${2:-1.5}
median() {
  "$B" --benchmark_filter="Step/n:20000/h:240/threads:$1\$" --benchmark_min_time=0.1 \
    --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_format=csv 2>/dev/null |
    awk -F, '/_median"/ { print $3 }'
}
one=$(median 1)
two=$(median 2)
awk -v one="$one" -v two="$two" -v target="$TARGET" 'BEGIN {
  s = one / two
  printf "20000 particles, 320x240: 1 thread %.0f us, 2 threads %.0f us, speed-up %.2fx (target %.2fx)\n", one, two, s, target
  exit !(s >= target)
}'
