#!/bin/sh
# make install into a temporary prefix; a user program built with
# `pkg-config --cflags --libs vpms` alone runs (vpms_init -> VPMS_OK); the same
# program built with another VPMS_QUEUE_LEN gets VPMS_E_ABI from vpms_init and
# no byte past its (smaller) object is written.
#   sh test/install/install-test.sh BUILD
set -u
BUILD=${1:-build}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
ok() { echo "install-test: PASS $*"; pass=$((pass + 1)); }
ko() { echo "install-test: FAIL $*"; fail=$((fail + 1)); }

if make -s -C "$ROOT" BUILD="$BUILD" install PREFIX="$tmp/prefix" DESTDIR="$tmp/dest" > "$tmp/install.log" 2>&1; then
    ok "make install PREFIX=$tmp/prefix DESTDIR=$tmp/dest"
else
    ko "make install"; tail -n 5 "$tmp/install.log"
fi
P=$tmp/dest$tmp/prefix
for f in include/vpms/vpms.h include/vpms/version.h lib/libvpms.a lib/pkgconfig/vpms.pc \
         bin/vpms-sim bin/vpms-bench bin/vpms-log2csv bin/vpms-can-dbc share/vpms/vpms.dbc \
         share/vpms/lcm/imu_msg_t.lcm; do
    [ -e "$P/$f" ] || ko "missing $f"
done
# DESTDIR staging: the .pc names the final prefix; point pkg-config at the stage.
grep -q "^prefix=$tmp/prefix\$" "$P/lib/pkgconfig/vpms.pc" && ok "vpms.pc prefix" || ko "vpms.pc prefix"
export PKG_CONFIG_PATH="$P/lib/pkgconfig"
flags=$(pkg-config --define-variable=prefix="$P" --cflags --libs vpms) || { ko "pkg-config vpms"; flags=""; }
echo "install-test: pkg-config --cflags --libs vpms: $flags"
cp "$ROOT/test/install/app.c" "$tmp/app.c"
# shellcheck disable=SC2086
if cc -std=c99 -pedantic -Wall -Werror "$tmp/app.c" -o "$tmp/app" $flags && out=$("$tmp/app"); then
    ok "app with pkg-config flags: $out"
else
    ko "app with pkg-config flags: ${out:-did not build}"
fi
# shellcheck disable=SC2086
if cc -std=c99 "$tmp/app.c" -o "$tmp/app16" $flags -UVPMS_QUEUE_LEN -DVPMS_QUEUE_LEN=16; then
    out=$("$tmp/app16"); rc=$?
    case "$rc:$out" in
    3:*VPMS_E_ABI*", 0 guard bytes written"*) ok "app with -DVPMS_QUEUE_LEN=16: $out" ;;
    *) ko "app with -DVPMS_QUEUE_LEN=16 (rc $rc): $out" ;;
    esac
else
    ko "app16 did not build"
fi
echo "install-test: $pass passed, $fail failed"
