#!/bin/sh
# Issue 12, short: the paper scenario with the fuselage (NS and IMUs) rotating
# 0.02 deg at 9 Hz about every axis, NS attitude at 10 Hz (above its Nyquist),
# IMU1 flexing against the NS as in the paper preset, 120 s, seeds 1-4 (means
# over the runs: one seed's floor can be ~1 mm on an axis).
#  - negative control: the NS attitude carried with the NS's own rate under a
#    broadband rotation (0.1 deg RMS, 0.5-10 Hz): far off the DS floor (> 50 %);
#  - default (IMU1 with its smoothed mounting, ns.attitude_carry = 3): every
#    axis within 10 % of the DS floor, mean NEES in [3, 12].
# Usage: sh test/flight/base_rotation.sh BUILD
B=${1:-build}
SIM=$B/vpms-sim
OUT=$B/test-flight
pass=0
fail=0
mkdir -p "$OUT"

vec() { # key file -> "a b c"
    sed -n "s/^ *\"$1\": \[\(.*\)\],*$/\1/p" "$2" | tr -d ','
}
# worst |total - floor| / floor over the axes, and the NEES
check() { # dir -> "ratio nees"
    d=$(vec disp_rms_m "$1/summary.json")
    f=$(vec ds_floor_m "$1/summary.json")
    n=$(sed -n 's/^ *"nees_mean": \([^,]*\),*$/\1/p' "$1/summary.json")
    echo "$d $f $n" | awk '{m=0; for(i=1;i<=3;i++){r=($i-$(i+3))/$(i+3); if(r<0)r=-r; if(r>m)m=r}; printf "%.3f %.3f\n", m, $7}'
}
run() { # name args...
    name=$1
    shift
    if ! "$SIM" --duration 120 --runs "${RUNS:-4}" --quiet --out "$OUT/$name" "$@" >"$OUT/$name.log" 2>&1; then
        echo "base_rotation: $name: vpms-sim failed"
        return 1
    fi
    check "$OUT/$name"
}
ok() { pass=$((pass + 1)); echo "base_rotation: PASS $1"; }
ko() { fail=$((fail + 1)); echo "base_rotation: FAIL $1"; }

r=$(run own-rate --ns-carry ns --fus-bb 0.1,0.1,0.1 --fus-band 0.5:10) || r="0 0"
set -- $r
if awk "BEGIN{exit !($1 > 0.5)}"; then ok "own-rate carry, broadband, leaves the DS floor (worst axis $1)"; else ko "own-rate carry, broadband: worst axis $1, expected > 0.5"; fi

r=$(run default --fus-sine 9:0.02,0.02,0.02) || r="9 0"
set -- $r
if awk "BEGIN{exit !($1 <= 0.10)}"; then ok "default carry at the DS floor (worst axis $1)"; else ko "default carry: worst axis $1, expected <= 0.10"; fi
if awk "BEGIN{exit !($2 >= 3 && $2 <= 12)}"; then ok "default carry NEES $2 in [3, 12]"; else ko "default carry NEES $2 not in [3, 12]"; fi

# broadband 0.1 deg RMS 0.5-10 Hz: 8 seeds (over 4 the Y floor is too small to
# judge 10 %); NEES measured 11.9 (20 runs x 300 s: 11.9): at the edge, see README
r=$(RUNS=8 run default-broadband --fus-bb 0.1,0.1,0.1 --fus-band 0.5:10) || r="9 0"
set -- $r
if awk "BEGIN{exit !($1 <= 0.10)}"; then ok "default carry, broadband, at the DS floor (worst axis $1)"; else ko "default carry, broadband: worst axis $1, expected <= 0.10"; fi
if awk "BEGIN{exit !($2 >= 3 && $2 <= 12)}"; then ok "default carry, broadband, NEES $2 in [3, 12]"; else ko "default carry, broadband, NEES $2 not in [3, 12]"; fi

echo "base_rotation: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
