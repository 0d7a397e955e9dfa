#!/bin/sh
# Run every cmocka test binary given; print each one's output and a closing total.
# Exit non-zero if any binary fails (a crash counts as a failure too).
set -u
pass=0; fail=0; bad=""
for t in "$@"; do
    out=$("$t" 2>&1); rc=$?
    printf '%s\n' "$out"
    p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
    f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
    pass=$((pass + p)); fail=$((fail + f))
    if [ "$rc" -ne 0 ]; then
        bad="$bad $(basename "$t")"
        [ "$f" -eq 0 ] && fail=$((fail + 1))   # crashed before cmocka could count
    fi
done
[ -n "$bad" ] && echo "failing binaries:$bad"
echo "tests: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
