#!/bin/sh
# Run every test given and print a closing total.
#   cmocka binaries: run with cmocka's own JUnit XML output
#     (CMOCKA_MESSAGE_OUTPUT=xml, one file per group: $RESULTS/BINARY.GROUP.xml)
#     and counted from it (tests - failures - errors - skipped passed);
#   *.sh scripts (run as `sh script $BUILD`): counted from their closing
#     "[name: ]N passed, N failed[, N skipped]" line; a JUnit file with those
#     counts is written for them too ($RESULTS/SCRIPT.xml).
# RESULTS: ${TEST_RESULTS:-$BUILD/test-results} (for CI). Exit non-zero if
# anything fails (a crash, no XML, or a script with no summary counts as a
# failure). Skips are reported loudly, never as passes.
set -u
BUILD=${BUILD:-build}
RESULTS=${TEST_RESULTS:-$BUILD/test-results}
mkdir -p "$RESULTS"
pass=0; fail=0; skip=0; bad=""
# sum of attribute $1 over the <testsuite> elements of the files given
xml_sum() {
    a=$1; shift
    cat "$@" 2>/dev/null | sed -n "s/.*<testsuite [^>]* $a=\"\([0-9]*\)\".*/\1/p" | awk '{s+=$1} END {print s+0}'
}
script_junit() { # name pass fail skip output
    {
        printf '<?xml version="1.0" encoding="UTF-8" ?>\n<testsuites>\n'
        printf '  <testsuite name="%s" tests="%d" failures="%d" errors="0" skipped="%d" >\n' "$1" $(($2 + $3 + $4)) "$3" "$4"
        printf '    <system-out><![CDATA[%s]]></system-out>\n' "$(printf '%s' "$5" | sed 's/]]>/]] >/g')"
        printf '  </testsuite>\n</testsuites>\n'
    } > "$RESULTS/$1.xml"
}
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
        script_junit "$(basename "$t" .sh)" "$p" "$f" "$s" "$out"
        ;;
    *)
        name=$(basename "$t")
        rm -f "$RESULTS/$name".*.xml   # cmocka does not overwrite an existing file
        out=$(CMOCKA_MESSAGE_OUTPUT=xml CMOCKA_XML_FILE="$RESULTS/$name.%g.xml" "$t" 2>&1); rc=$?
        [ -n "$out" ] && printf '%s\n' "$out"
        xmls=$(ls "$RESULTS/$name".*.xml 2>/dev/null)
        if [ -z "$xmls" ]; then
            p=0; f=0; s=0
        else
            # shellcheck disable=SC2086
            n=$(xml_sum tests $xmls); f=$(( $(xml_sum failures $xmls) + $(xml_sum errors $xmls) ))
            # shellcheck disable=SC2086
            s=$(xml_sum skipped $xmls); p=$((n - f - s))
            # shellcheck disable=SC2086
            [ "$f" -gt 0 ] && sed -n '/<failure/,/<\/failure>/p' $xmls
        fi
        echo "$name: $p passed, $f failed$([ "$s" -gt 0 ] && echo ", $s skipped") (JUnit: $RESULTS/$name.*.xml)"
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
