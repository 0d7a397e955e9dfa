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
