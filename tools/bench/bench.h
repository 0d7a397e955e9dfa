/*
 * Bench binary protocol (driven by tools/bench.sh):
 *   --list    print "KEY CASE ITERS" per callgrind-measured case
 *   CASE      run that case; the measured work must run inside bench_measured()
 *   --report  print "KEY VALUE" per figure the binary measures itself
 * bench_measured() is the one function callgrind collects (--toggle-collect),
 * so setup and warm-up outside it do not count.
 */
#ifndef VPMS_BENCH_H
#define VPMS_BENCH_H

/* Defined by each bench binary; noinline so callgrind sees it as a function. */
__attribute__((noinline)) void bench_measured(int bench_case, long iters);

#endif
