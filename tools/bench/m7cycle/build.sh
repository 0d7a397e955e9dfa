#!/bin/sh
# Build the M7 bench image: build.sh BUILD_DIR (needs BUILD_DIR/cortex-m7/libvpms.a, make cross)
set -eu
B=$1/m7cycle
X="-mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -ffunction-sections -fdata-sections -ffp-contract=off"
I="-Iinclude -Itools/sim -Itest/support"
mkdir -p "$B"
for c in tools/bench/m7cycle/m7cycle.c tools/bench/m7cycle/startup.c tools/sim/rng.c test/support/ud_problem.c; do
    arm-none-eabi-gcc $X -std=c99 -Wall -Wextra -Werror $I -c "$c" -o "$B/$(basename "$c" .c).o"
done
arm-none-eabi-g++ $X -std=c++14 -Wall -Wextra -Werror -fno-exceptions -fno-rtti -DEIGEN_NO_MALLOC \
    -isystem /usr/include/eigen3 $I -c tools/bench/m7cycle/eigen_block_m7.cpp -o "$B/eigen_block_m7.o"
arm-none-eabi-g++ $X -nostartfiles -T tools/bench/m7cycle/link.ld --specs=nano.specs --specs=nosys.specs \
    -Wl,--gc-sections "$B/startup.o" "$B/m7cycle.o" "$B/eigen_block_m7.o" "$B/rng.o" "$B/ud_problem.o" \
    "$1/cortex-m7/libvpms.a" -lm -o "$B/m7cycle.elf"
