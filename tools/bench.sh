#!/bin/sh
# Usage: bench.sh BUILD_DIR bench_binary...
# Protocol of a bench binary (see tools/bench/bench.h):
#   BIN --list        lines "KEY CASE ITERS": callgrind-measured cases
#   BIN CASE          runs CASE; the measured work is inside bench_measured()
#   BIN --report      lines "KEY VALUE": figures the binary measures itself
# Instruction counts come from callgrind (repeatable), divided by ITERS.
# All figures are printed and written to BUILD_DIR/bench.json, one key each.
set -eu
build=$1; shift
command -v valgrind >/dev/null || { echo "bench: valgrind missing (make deps)" >&2; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
: > "$tmp/kv"
for b in "$@"; do
    "$b" --list | while read -r key case iters; do
        out="$tmp/cg.$key"
        valgrind --tool=callgrind --collect-atstart=no --toggle-collect=bench_measured \
            --callgrind-out-file="$out" "$b" "$case" >/dev/null 2>"$tmp/vg.log" \
            || { cat "$tmp/vg.log" >&2; exit 1; }
        total=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p; s/^summary: *\([0-9]*\).*/\1/p' "$out" | head -n 1)
        per=$(awk -v t="$total" -v n="$iters" 'BEGIN { printf "%.0f", t / n }')
        echo "$key $per" >> "$tmp/kv"
        printf '  %-28s %12s instructions\n' "$key" "$per"
    done
    "$b" --report | while read -r key value; do
        echo "$key $value" >> "$tmp/kv"
        printf '  %-28s %12s\n' "$key" "$value"
    done
done
awk 'BEGIN { print "{" } { line[NR] = sprintf("  \"%s\": %s", $1, $2) }
     END { for (i = 1; i <= NR; i++) print line[i] (i < NR ? "," : ""); print "}" }' \
    "$tmp/kv" > "$build/bench.json"
echo "bench: wrote $build/bench.json"
