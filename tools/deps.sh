#!/bin/sh
# Install (as root) or name the Debian packages vpms needs, then make the pinned
# plotting venv (tools/venv.sh). Used by make check/demo.
# One list, so every target agrees on what "installed" means.
set -eu
PKGS="libcmocka-dev gcc-arm-none-eabi libnewlib-arm-none-eabi valgrind can-utils qemu-system-x86 busybox-static cpio xz-utils"
# LCM bench tooling (issue 6): C library + lcm-gen/lcm-logger, Java jar and
# jchart2d for lcm-spy, glib for pkg-config --libs lcm, iproute2 + util-linux
# (unshare) for the private-namespace UDP test, a JDK to build the type jar.
PKGS="$PKGS liblcm-dev liblcm-bin liblcm-java libjchart2d-java libglib2.0-dev pkg-config iproute2 util-linux default-jdk-headless"
# plotting for make demo (tools/plot_sim.py runs on Debian's /usr/bin/python3);
# python3-venv for the pinned venv of tools/plot_lcm.py (tools/venv.sh, below)
PKGS="$PKGS python3-matplotlib python3-numpy python3-venv"
# Further lists, one per topic: tools/deps.d/*.txt (package names, # comments).
for f in "$(dirname "$0")"/deps.d/*.txt; do
    if [ -f "$f" ]; then PKGS="$PKGS $(sed 's/#.*//' "$f" | tr '\n' ' ')"; fi
done

missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
if [ -z "$missing" ]; then
    :
elif [ "$(id -u)" -eq 0 ]; then
    echo "deps: installing:$missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq --no-install-recommends $missing >/dev/null
    echo "deps: installed:$missing"
else
    echo "deps: missing Debian packages:$missing" >&2
    echo "deps: run as root:  apt-get install -y$missing" >&2
    exit 1
fi

# Pinned PyPI packages for tools/plot_lcm.py in ${BUILD:-build}/venv. Never
# fails: offline it says so and the plot test skips.
sh "$(dirname "$0")/venv.sh"
