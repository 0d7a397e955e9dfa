#!/bin/sh
# Run every test given and print a closing total.
#   cmocka binaries: counted from cmocka's "[  PASSED  ]" / "[  FAILED  ]" lines;
#   *.sh scripts (run as `sh script $BUILD`): counted from their closing
#   "[name: ]N passed, N failed[, N skipped]" line.
# Exit non-zero if anything fails (a crash or a script with no summary counts as
# a failure). Skips are reported loudly, never as passes.
set -u
BUILD=${BUILD:-build}
pass=0; fail=0; skip=0; bad=""
for t in "$@"; do
    case "$t" in
    *.sh)
        out=$(sh "$t" "$BUILD" 2>&1); rc=$?
        printf '%s\n' "$out"
        line=$(printf '%s\n' "$out" | grep -E '^([A-Za-z0-9_-]+: )?[0-9]+ passed, [0-9]+ failed' | tail -n 1)
        p=$(printf '%s' "$line" | sed -n 's/.*\b\([0-9][0-9]*\) passed.*/\1/p'); p=${p:-0}
        f=$(printf '%s' "$line" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p'); f=${f:-0}
        s=$(printf '%s' "$line" | sed -n 's/.* \([0-9][0-9]*\) skipped.*/\1/p'); s=${s:-0}
        [ -z "$line" ] && f=$((f + 1))
        ;;
    *)
        out=$("$t" 2>&1); rc=$?
        printf '%s\n' "$out"
        p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
        f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
        s=0
        ;;
    esac
    pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s))
    if [ "$rc" -ne 0 ]; then
        bad="$bad $(basename "$t")"
        [ "$f" -eq 0 ] && fail=$((fail + 1))   # crashed or failed before it could count
    fi
done
[ -n "$bad" ] && echo "failing:$bad"
[ "$skip" -gt 0 ] && echo "SKIPPED: $skip test(s) could not run here (see their lines above)"
if [ "$skip" -gt 0 ]; then
    echo "tests: $pass passed, $fail failed, $skip skipped"
else
    echo "tests: $pass passed, $fail failed"
fi
[ "$fail" -eq 0 ]
