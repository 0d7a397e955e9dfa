# ---- Emulated Cortex-M7 (issue 11): example firmware, target test, M7 figures ----
#   make target-build   the recorded stream, host replay, firmware ELF, QEMU plugin
#   make target-test    host replay + the firmware under qemu-system-arm -M mps2-an500:
#                       outputs bit-identical to the host run (part of make check)
#   make target-bench   M7 instruction counts (TCG plugin), stack, sizes (keys m7_*)
#   make target-profile M7 instructions per tick by file (stage) and function
#   make cross          also: static worst-case stack from -fcallgraph-info=su
# The firmware links the unmodified make-cross library $(XBUILD)/libvpms.a.
TGT          := $(BUILD)/target
comma        := ,
TGT_DURATION ?= 2
TGT_SEED     ?= 1
FW_DIR       := port/cortexm/mps2
FW_LD        := $(FW_DIR)/mps2-an500.ld
FW_HDRS      := $(wildcard $(FW_DIR)/*.h) $(HDRS)
FW_SRCS      := $(FW_DIR)/startup.c $(FW_DIR)/semihost.c $(FW_DIR)/main.c $(FW_DIR)/fw_app.c $(FW_DIR)/fw_marks.c
FW_OBJS      := $(FW_SRCS:$(FW_DIR)/%.c=$(TGT)/fw/%.o) $(TGT)/fw/stream.o
FW_ELF       := $(TGT)/vpms-fw.elf
TGT_RECORD   := $(TGT)/vpms-target-record
TGT_STREAM   := $(TGT)/stream.c
TGT_REPLAY   := $(TGT)/host-replay
TGT_PLUGIN   := $(TGT)/insn_plugin.so
TGT_CPPFLAGS := $(HOST_CPPFLAGS) -I$(FW_DIR)
M7_BENCH     := $(BUILD)/bench/m7_bench

.PHONY: target-build target-test target-bench target-stack target-profile

$(TGT_RECORD): tools/target/vpms-target-record.c $(FW_DIR)/fw_app.c $(SIMLIB) $(LIB) $(FW_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(TGT_CPPFLAGS) tools/target/vpms-target-record.c \
	  $(FW_DIR)/fw_app.c tools/target/host_marks.c -o $@ $(SIMLIB) $(LIB) $(LDLIBS_HOST)

# The stream is regenerated whenever the recorder (or the library under it) changes.
$(TGT_STREAM): $(TGT_RECORD)
	$(TGT_RECORD) --duration $(TGT_DURATION) --seed $(TGT_SEED) --out $@

$(TGT_REPLAY): tools/target/host_replay.c tools/target/host_marks.c $(FW_DIR)/fw_app.c $(TGT_STREAM) $(LIB) $(FW_HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(TGT_CPPFLAGS) tools/target/host_replay.c \
	  tools/target/host_marks.c $(FW_DIR)/fw_app.c $(TGT_STREAM) -o $@ $(LIB) $(LDLIBS_HOST)

# Firmware: the core's warnings and the make-cross flags (XFLAGS).
$(TGT)/fw/%.o: $(FW_DIR)/%.c $(FW_HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -I$(FW_DIR) -c $< -o $@
$(TGT)/fw/stream.o: $(TGT_STREAM) $(FW_HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -I$(FW_DIR) -c $< -o $@

FW_LINK = $(XCC) $(XFLAGS) -nostartfiles --specs=nosys.specs -T $(FW_LD) -Wl,--gc-sections
$(FW_ELF): $(FW_OBJS) $(XBUILD)/libvpms.a $(FW_LD)
	$(FW_LINK) -Wl,-Map,$(TGT)/vpms-fw.map $(FW_OBJS) $(XBUILD)/libvpms.a -lm -o $@

# Split scheduling: the same sources, main.c with FW_SPLIT_SCHED=1.
FW_SPLIT_ELF := $(TGT)/vpms-fw-split.elf
$(TGT)/fw/main-split.o: $(FW_DIR)/main.c $(FW_HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -I$(FW_DIR) -DFW_SPLIT_SCHED=1 -c $< -o $@
$(FW_SPLIT_ELF): $(filter-out %/main.o,$(FW_OBJS)) $(TGT)/fw/main-split.o $(XBUILD)/libvpms.a $(FW_LD)
	$(FW_LINK) -Wl,-Map,$(TGT)/vpms-fw-split.map $(filter %.o,$^) $(XBUILD)/libvpms.a -lm -o $@

# Negative control: the same firmware expecting a wrong digest must fail (exit 1).
FW_BAD_ELF := $(TGT)/vpms-fw-bad.elf
$(TGT)/fw/stream-bad.o: $(TGT_STREAM) $(FW_HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -I$(FW_DIR) -DFW_DIGEST_XOR=1u -c $< -o $@
$(FW_BAD_ELF): $(filter-out %/stream.o,$(FW_OBJS)) $(TGT)/fw/stream-bad.o $(XBUILD)/libvpms.a $(FW_LD)
	$(FW_LINK) $(filter %.o,$^) $(XBUILD)/libvpms.a -lm -o $@

# QEMU TCG plugin (host shared object; API v1 declared in the source).
$(TGT_PLUGIN): tools/target/insn_plugin.c
	@mkdir -p $(@D)
	$(CC) -std=c99 -Wall -Wextra -Werror -O2 -fPIC -shared $< -o $@

# The UD filter cycle beside the conventional and dense filters on the M7
# (tools/bench/bench_ud.c's problems; test/support cross-compiled).
UDB_ELF  := $(TGT)/m7-ud-bench.elf
UDB_SRCS := tools/target/m7_ud_bench.c test/support/ud_problem.c test/support/ref_filter.c tools/sim/rng.c
UDB_OBJS := $(addprefix $(TGT)/udb/,$(notdir $(UDB_SRCS:.c=.o)))
UDB_CPPFLAGS := $(CPPFLAGS) -Itools/sim -Itest/support -I$(FW_DIR) -Itools/bench/m7cycle
$(TGT)/udb/%.o: $(HDRS) $(wildcard test/support/*.h)
	@mkdir -p $(@D)
	$(XCC) $(HOST_WARN) $(XFLAGS) $(UDB_CPPFLAGS) -c $(filter %/$*.c,$(UDB_SRCS)) -o $@
$(UDB_OBJS): $(UDB_SRCS)
# The Eigen block-sparse peer (tools/bench/peer_eigen, lean's M7 entry points).
XCXX ?= $(CROSS_COMPILE)g++
EIGEN_INC ?= /usr/include/eigen3
$(TGT)/udb/eigen_block_m7.o: tools/bench/m7cycle/eigen_block_m7.cpp tools/bench/peer_eigen/eigen_block.hpp $(HDRS)
	@mkdir -p $(@D)
	$(XCXX) -std=c++14 -Wall -Wextra -Werror -fno-exceptions -fno-rtti -DEIGEN_NO_MALLOC $(XFLAGS) \
	  -isystem $(EIGEN_INC) $(UDB_CPPFLAGS) -Itools/bench/m7cycle -c $< -o $@
$(TGT)/udb/m7_ud_bench.o: tools/bench/m7cycle/m7cycle.h
$(UDB_ELF): $(UDB_OBJS) $(TGT)/udb/eigen_block_m7.o $(TGT)/fw/startup.o $(TGT)/fw/semihost.o $(TGT)/fw/fw_marks.o $(XBUILD)/libvpms.a $(FW_LD)
	$(FW_LINK) $(filter %.o,$^) $(XBUILD)/libvpms.a -lm -o $@

target-build: $(FW_ELF) $(FW_SPLIT_ELF) $(FW_BAD_ELF) $(UDB_ELF) $(TGT_REPLAY) $(TGT_PLUGIN)

target-test: target-build
	@STACK_MAX=$(STACK_MAX) sh tools/target/target-test.sh $(BUILD)

# Static stack: the core again with -fstack-usage -fcallgraph-info=su (same
# code as the library; the flags only write .su/.ci files), chains summed.
XSU_OBJS := $(CORE_SRCS:src/%.c=$(XBUILD)/su/%.o)
$(XBUILD)/su/%.o: src/%.c $(HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -fstack-usage -fcallgraph-info=su -c $< -o $@
# The static chains of vpms_step, vpms_run_tick(_split), vpms_epoch and
# vpms_init must stay within STACK_MAX bytes (default 2048: issue 11's target;
# make cross STACK_MAX= only reports); target-test holds the painted
# high-water of the firmware to the same limit.
STACK_MAX ?= 2048
target-stack: $(XSU_OBJS)
	@$(PYTHON) tools/target/stack-chain.py $(if $(STACK_MAX),--max $(STACK_MAX)) \
	  vpms_step,vpms_run_tick,vpms_run_tick_split,vpms_epoch,vpms_init $(XSU_OBJS:%.o=%.ci) > $(XBUILD)/stack-chain.txt; \
	  rc=$$?; cat $(XBUILD)/stack-chain.txt; exit $$rc
cross: target-stack

# Bench: bench.sh protocol wrapper (--list prints nothing, --report the m7_* keys).
$(M7_BENCH): tools/target/bench-m7.sh target-build
	@mkdir -p $(@D)
	printf '#!/bin/sh\nexec sh "%s/tools/target/bench-m7.sh" "%s" "$$@"\n' "$(CURDIR)" "$(abspath $(BUILD))" > $@
	chmod +x $@
bench: $(M7_BENCH)
BENCH_EXTRA += $(M7_BENCH)
target-bench: $(M7_BENCH)
	@$(M7_BENCH) --report

# PROFILE=split: the split firmware (ticks = the 1 kHz context; "epoch tick" =
# the hand-off ticks; the filter task is outside the ticks), at ~500 MIPS.
PROFILE ?= step
PROFILE_ELF := $(if $(filter split,$(PROFILE)),$(FW_SPLIT_ELF),$(FW_ELF))
target-profile: target-build
	@$(if $(filter split,$(PROFILE)),FW_ICOUNT=shift=1$(comma)sleep=off) sh tools/target/run-fw.sh \
	  $(PROFILE_ELF) $(TGT)/profile-qemu.log $(TGT_PLUGIN) $(TGT)/profile-plugin.txt profile=$(TGT)/profile-tb.txt
	@$(PYTHON) tools/target/profile.py $(PROFILE_ELF:.elf=.map) $(TGT)/profile-tb.txt \
	  $(TGT)/profile-plugin.txt 40

CHECK_BUILD += target-build
CHECK_RUN   += tools/target/target-test.sh
