#!/bin/sh
# Usage: check-nopubsub.sh CROSS_COMPILE image.elf
# The Cortex-M7 telemetry image (no-pubsub LCM output + health encode/decode)
# must link and hold no heap, stdio, exit or abort symbol.
set -eu
X=$1; elf=$2
echo "cross-lcm: no-pubsub output/health encode+decode for Cortex-M7 (${X}size, bytes)"
${X}size "$elf"
forbidden='^(malloc|calloc|realloc|free|_malloc_r|_free_r|printf|fprintf|sprintf|snprintf|puts|fputs|exit|_exit|abort)$'
bad=$(${X}nm "$elf" | awk '{print $NF}' | grep -E "$forbidden" || true)
if [ -n "$bad" ]; then
    echo "cross-lcm: FORBIDDEN symbols in $elf:" $bad >&2
    exit 1
fi
for f in vpms_output_msg_t_encode vpms_output_msg_t_decode vpms_health_msg_t_encode vpms_health_msg_t_decode; do
    ${X}nm "$elf" | grep -q " T $f\$" || { echo "cross-lcm: $f missing from the image" >&2; exit 1; }
done
echo "cross-lcm: output/health encode+decode link without heap, stdio, exit or abort"
