#!/bin/sh
# The CLI conventions, table-driven over every tool: --help (exit 0, usage and
# option rows), --version (exit 0, "PROG (vpms) VERSION"), an unknown option
# (exit 2, "unknown option 'X'"), a missing file and a wrong file (non-zero,
# a message naming the problem).
#   sh test/host/cli.sh BUILD
set -u
B=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
VER=$(sed -n 's/^#define VPMS_VERSION "\(.*\)"$/\1/p' "$ROOT/include/vpms/version.h")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { pass=$((pass + 1)); }
ko() { echo "cli: FAIL $*"; fail=$((fail + 1)); }
NOFILE=$tmp/does-not-exist
WRONG=$ROOT/README.md

# tool | arguments with a missing file | arguments with a wrong file ("-": has no file argument)
cat > "$tmp/table" <<TAB
vpms-sim|--write-config $NOFILE/x.ini|--out $WRONG --duration 1 --quiet
vpms-bench|--replay $NOFILE|--replay $WRONG
vpms-log2csv|$NOFILE|$WRONG
vpms-can-sim|--can $NOFILE|--can $WRONG
vpms-can-run|--can $NOFILE --duration 1|--can $WRONG --duration 1
vpms-can-dbc|-|-
vpms-config|--check $NOFILE|--check $WRONG
vpms-noise|$NOFILE --out $tmp/n|$WRONG --out $tmp/n
vpms-record|$NOFILE/x.lcm --start-timeout-s 1|$WRONG/x.lcm --start-timeout-s 1
TAB

run() { # expected-rc pattern cmd...
    want=$1; pat=$2; shift 2
    out=$("$@" 2>&1); rc=$?
    case "$want" in
    nz) [ "$rc" -ne 0 ] && [ "$rc" -ne 2 ] ;;
    *) [ "$rc" -eq "$want" ] ;;
    esac || { ko "$* -> rc $rc (want $want): $(printf '%s' "$out" | head -n 2)"; return; }
    printf '%s' "$out" | grep -q -- "$pat" || { ko "$* -> no '$pat' in: $(printf '%s' "$out" | head -n 2)"; return; }
    ok
}
while IFS='|' read -r tool missing wrong; do
    exe=$B/$tool
    [ -x "$exe" ] || { ko "$exe not built"; continue; }
    run 0 "^usage: $tool" "$exe" --help
    run 0 "--version" "$exe" --help
    run 0 "^$tool (vpms) $VER\$" "$exe" --version
    run 2 "unknown option '--no-such-option'" "$exe" --no-such-option
    run 2 "unknown option '-q'" "$exe" -q
    # shellcheck disable=SC2086
    [ "$missing" = - ] || run nz "$tool: " "$exe" $missing
    # shellcheck disable=SC2086
    [ "$wrong" = - ] || run nz "$tool: " "$exe" $wrong
done < "$tmp/table"
# every option row of --help names its argument's unit or range: [..]
for tool in vpms-sim vpms-bench vpms-log2csv vpms-can-sim vpms-can-run; do
    n=$("$B/$tool" --help | grep -c '^  --[a-z-]* [A-Z_]* .*\[.*\]$')
    [ "$n" -ge 3 ] && ok || ko "$tool --help: $n option rows with a unit/range"
done
echo "cli: $pass passed, $fail failed"
