#!/bin/sh
# Write vpms.pc for an installed prefix, carrying the build options the library
# was compiled with (their effective values, asked of the preprocessor with the
# build's CPPFLAGS), so that `pkg-config --cflags vpms` compiles applications
# with the same sizeof(vpms_t) as the library (the ABI guard of vpms_init
# refuses any other).
#   sh tools/gen-pc.sh PREFIX CC "CPPFLAGS" > vpms.pc
set -eu
prefix=$1; cc=$2; cppflags=$3
root=$(cd "$(dirname "$0")/.." && pwd)
opts="VPMS_QUEUE_LEN VPMS_UD_MAX_N VPMS_UD_MAX_Q VPMS_UD_MAX_M VPMS_DEFAULT_IMU_RATE_HZ"
src=$(printf '#include "vpms/vpms.h"\n'; for o in $opts; do printf 'vpms_opt_%s %s\n' "$o" "$o"; done)
# shellcheck disable=SC2086
defs=$(printf '%s\n' "$src" | $cc -E -P -I"$root/include" $cppflags -x c - | sed -n 's/^vpms_opt_\([A-Z0-9_]*\) *\(.*\)$/-D\1=\2/p' | tr -d ' ' | tr '\n' ' ')
[ -n "$defs" ] || { echo "gen-pc: could not read the build options" >&2; exit 1; }
ver=$(printf '#include "vpms/version.h"\nvpms_ver VPMS_VERSION\n' | $cc -E -P -I"$root/include" -x c - | sed -n 's/^vpms_ver "\(.*\)"$/\1/p')
cat <<PC
prefix=$prefix
exec_prefix=\${prefix}
includedir=\${prefix}/include
libdir=\${exec_prefix}/lib
datadir=\${prefix}/share/vpms

Name: vpms
Description: Wing vibration parameters from two IMUs, a displacement sensor and the NS (UD Kalman filters), C99
Version: $ver
Cflags: -I\${includedir} ${defs% }
Libs: -L\${libdir} -lvpms -lm
PC
