# ---- Issue 11, lean numerical core: Eigen peer of the UD filter cycle ----------
# tools/bench/peer_eigen/bench_eigen_block.cpp: a block-sparse conventional KF
# in Eigen 3 (fixed-size, no heap) on bench_ud's problems, g++ -O2, plain
# arithmetic (-ffp-contract=off, as the core). make bench keys:
# eigen_block_cycle_instr_n51/_n39, ud_over_eigen_block_n51/_n39 and the check
# eigen_block_vs_ud_relerr_n51/_n39 (same P as the UD filter).
CXX           ?= g++
EIGEN_INC     ?= /usr/include/eigen3
PEER_EIGEN    := $(BUILD)/bench/peer_eigen_block
PEER_EIGEN_FLAGS := -std=c++14 -O2 -g -Wall -Wextra -Werror -ffp-contract=off -DEIGEN_NO_MALLOC \
                    -isystem $(EIGEN_INC)

$(PEER_EIGEN): tools/bench/peer_eigen/bench_eigen_block.cpp tools/bench/peer_eigen/eigen_block.hpp $(LIB) $(SIMLIB) $(TSUPLIB) $(HDRS) \
               $(BUILD)/bench/bench_ud
	@mkdir -p $(@D)
	$(CXX) $(PEER_EIGEN_FLAGS) $(HOST_CPPFLAGS) $< -o $@ $(TSUPLIB) $(SIMLIB) $(LIB) -lm

BENCH_EXTRA += $(PEER_EIGEN)
bench: $(PEER_EIGEN)

# Cortex-M7 figures of the same cycle (tools/bench/m7cycle): a bare-metal image
# for QEMU mps2-an500 (UD cycle + the Eigen peer, arm-none-eabi-g++, no heap),
# instructions counted with QEMU -icount through SysTick. Keys m7icount_ud_cycle_instr_*,
# m7icount_eigen_block_cycle_instr_*, m7icount_ud_over_eigen_block_*, per-part m7icount_ud_*_instr_*
# (prefix m7icount_: tools/target/bench-m7.sh reports m7_ud_cycle_instr_* from its TCG plugin).
#   make bench-m7cycle   just these figures
M7CYCLE_ELF  := $(BUILD)/m7cycle/m7cycle.elf
M7CYCLE      := $(BUILD)/bench/m7cycle
M7CYCLE_DEPS := $(wildcard tools/bench/m7cycle/*.c tools/bench/m7cycle/*.cpp tools/bench/m7cycle/*.h) \
                tools/bench/m7cycle/link.ld tools/bench/m7cycle/build.sh \
                tools/bench/peer_eigen/eigen_block.hpp tools/sim/rng.c test/support/ud_problem.c
$(M7CYCLE_ELF): $(M7CYCLE_DEPS) $(XBUILD)/libvpms.a $(HDRS)
	sh tools/bench/m7cycle/build.sh $(BUILD)
$(M7CYCLE): $(M7CYCLE_ELF) tools/bench/m7cycle/m7cycle.sh
	@mkdir -p $(@D)
	printf '#!/bin/sh\nexec sh "%s/tools/bench/m7cycle/m7cycle.sh" "%s" "$$@"\n' "$(CURDIR)" "$(abspath $(M7CYCLE_ELF))" > $@
	chmod +x $@
BENCH_EXTRA += $(M7CYCLE)
bench: $(M7CYCLE)
.PHONY: bench-m7cycle
bench-m7cycle: $(M7CYCLE)
	@$(M7CYCLE) --report
