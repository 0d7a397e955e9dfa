#!/bin/sh
# make check: run each libFuzzer target (built by make fuzz-build) once over its
# committed seed corpus test/fuzz/corpus/<target>/ (no mutation: a regression run).
# Any crash or sanitizer report fails. Closing line: "fuzz-smoke: N passed, N failed".
BUILD=${1:-build}
dir=$(dirname "$0")
pass=0; fail=0; skip=0
for src in "$dir"/fuzz_*.c; do
    t=$(basename "$src" .c)
    bin="$BUILD/fuzz/$t"
    if [ ! -x "$bin" ]; then
        echo "fuzz-smoke: SKIP $t: $bin not built (needs clang; make fuzz-build)"
        skip=$((skip + 1)); continue
    fi
    n=$(ls "$dir/corpus/$t" 2>/dev/null | wc -l)
    if [ "$n" -eq 0 ]; then
        echo "fuzz-smoke: $t: no corpus in $dir/corpus/$t"; fail=$((fail + 1)); continue
    fi
    if out=$("$bin" -runs=0 "$dir/corpus/$t" 2>&1); then
        echo "fuzz-smoke: $t: $n corpus inputs ok"; pass=$((pass + 1))
    else
        printf '%s\n' "$out" | tail -n 30
        echo "fuzz-smoke: $t: FAILED"; fail=$((fail + 1))
    fi
done
if [ "$skip" -gt 0 ]; then
    echo "fuzz-smoke: $pass passed, $fail failed, $skip skipped"
else
    echo "fuzz-smoke: $pass passed, $fail failed"
fi
[ "$fail" -eq 0 ]
