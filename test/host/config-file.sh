#!/bin/sh
# vpms-config: the default file round-trips; bad files fail with their line.
#   sh test/host/config-file.sh BUILD
set -u
B=${1:-build}/vpms-config
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { echo "config-file: PASS $*"; pass=$((pass + 1)); }
ko() { echo "config-file: FAIL $*"; fail=$((fail + 1)); }

"$B" --write-default "$tmp/d.ini" && ok "--write-default" || ko "--write-default"
"$B" --check "$tmp/d.ini" >/dev/null && ok "--check of the defaults" || ko "--check of the defaults"
"$B" --print "$tmp/d.ini" > "$tmp/p.ini" && sed 1d "$tmp/d.ini" > "$tmp/d1" && sed 1d "$tmp/p.ini" > "$tmp/p1" &&
    cmp -s "$tmp/d1" "$tmp/p1" && ok "--print reproduces the file" || ko "--print differs"
n=$(grep -c '^[a-z_0-9]*\(\[[0-9]\]\)\? = ' "$tmp/d.ini")
[ "$n" -eq 62 ] && ok "62 keys (14 system, 2 x 14 imu, 2 x 3 init, 7 ds, 7 ns)" || ko "$n keys, expected 62"
# an edited value is read back
sed 's/^gyro_arw_rad_s_rthz = .*/gyro_arw_rad_s_rthz = 2.5e-6/' "$tmp/d.ini" > "$tmp/e.ini"
"$B" --print "$tmp/e.ini" | grep -q '^gyro_arw_rad_s_rthz = 2.5e-06$' && ok "edited value read" || ko "edited value"

# expect FILE LINE PATTERN: --check fails (exit 1) naming FILE:LINE and PATTERN
expect() {
    out=$("$B" --check "$1" 2>&1); rc=$?
    if [ "$rc" -eq 1 ] && printf '%s' "$out" | grep -q "$(basename "$1"):$2: .*$3"; then
        ok "$(basename "$1"): $out"
    else
        ko "$(basename "$1") (rc $rc, want line $2 '$3'): $out"
    fi
}
printf '[system]\nimu_rate_hz = 1000\n; comment\nimu_rat_hz = 100\n' > "$tmp/unknown-key.ini"
expect "$tmp/unknown-key.ini" 4 "unknown key 'imu_rat_hz'"
printf '[imu0]\ngyro_arw_rad_s_rthz = 1e-6\n[imu2]\nx = 1\n' > "$tmp/unknown-section.ini"
expect "$tmp/unknown-section.ini" 4 "unknown section \[imu2\]"
printf '\n\n[ds]\nmax_range_m = 5000\n' > "$tmp/range.ini"
expect "$tmp/range.ini" 4 "out of range 0.1 .. 1000 m"
printf '[system]\nphi_order = 2.5\n' > "$tmp/whole.ini"
expect "$tmp/whole.ini" 2 "whole numbers"
printf '[ns]\nmax_age_s = fast\n' > "$tmp/nan.ini"
expect "$tmp/nan.ini" 2 "not a number"
printf '[ns]\nmax_age_s = 1\nmax_age_s = 2\n' > "$tmp/twice.ini"
expect "$tmp/twice.ini" 3 "given twice"
printf 'gate_nis = 9\n' > "$tmp/nosection.ini"
expect "$tmp/nosection.ini" 1 "unknown section"
printf '[system]\nthis is not ini\n' > "$tmp/syntax.ini"
expect "$tmp/syntax.ini" 2 "not a 'key = value' line"
# a rule between fields (each key in range)
printf '[system]\nds_rate_hz = 300\n' > "$tmp/rule.ini"
out=$("$B" --check "$tmp/rule.ini" 2>&1); rc=$?
[ "$rc" -eq 1 ] && printf '%s' "$out" | grep -q 'ds_rate_hz: breaks its rule' && ok "rule: $out" || ko "rule (rc $rc): $out"
"$B" --check "$tmp/missing.ini" 2>/dev/null; [ $? -eq 1 ] && ok "missing file: exit 1" || ko "missing file"
# summary.json echoes the version, the commit and the run's configuration
S=$(dirname "$B")/vpms-sim
if "$S" --duration 2 --quiet --out "$tmp/sim" > /dev/null && "$S" --write-config "$tmp/sim.ini" &&
    /usr/bin/python3 - "$tmp/sim/summary.json" "$tmp/sim.ini" "$(dirname "$0")/../../include/vpms/version.h" <<'PYEOF'
import json, re, sys
d = json.load(open(sys.argv[1]))
ver = re.search(r'#define VPMS_VERSION "(.*)"', open(sys.argv[3]).read()).group(1)
assert d["vpms_version"] == ver, d["vpms_version"]
assert re.match(r"^([0-9a-f]{7,40}(-dirty)?|unknown)$", d["git_commit"]), d["git_commit"]
ini, sec = {}, None
for line in open(sys.argv[2]):
    line = line.strip()
    if line.startswith("["):
        sec = line[1:-1]
    elif "=" in line and not line.startswith(";"):
        k, v = (x.strip() for x in line.split("=", 1))
        ini[(sec, k)] = float(v)
echo = {(s, k): v for s, kv in d["config"].items() for k, v in kv.items()}
assert len(echo) == 62 and echo == ini, set(echo.items()) ^ set(ini.items())
PYEOF
then
    ok "summary.json: version, commit, the 62 configuration fields (= --write-config)"
else
    ko "summary.json echo"
fi
echo "config-file: $pass passed, $fail failed"
