#!/bin/sh
# Usage: cross-report.sh CROSS_COMPILE core.o... -- footprint.o...
# Prints arm-none-eabi-size per core object and in total, the static RAM of the
# footprint units, and fails if any core object needs heap, stdio, exit or abort.
set -eu
X=$1; shift
core=""; foot=""; side=core
for a in "$@"; do
    if [ "$a" = "--" ]; then side=foot; continue; fi
    if [ $side = core ]; then core="$core $a"; else foot="$foot $a"; fi
done
echo "cross: Cortex-M7 core objects (${X}size, bytes)"
# shellcheck disable=SC2086
${X}size -t $core
if [ -n "$foot" ]; then
    echo "cross: footprint units (static state a firmware image holds)"
    # shellcheck disable=SC2086
    ${X}size -t $foot
fi
forbidden='^(malloc|calloc|realloc|free|printf|fprintf|sprintf|snprintf|vprintf|vfprintf|vsprintf|vsnprintf|puts|fputs|putchar|exit|_exit|abort)$'
status=0
for o in $core $foot; do
    bad=$(${X}nm -u "$o" | awk '{print $NF}' | grep -E "$forbidden" || true)
    if [ -n "$bad" ]; then
        echo "cross: FORBIDDEN symbols in $o: $bad" >&2
        status=1
    fi
done
[ $status -eq 0 ] && echo "cross: no heap, stdio, exit or abort references in the core"
exit $status
