# ---- Modal tracker, flutter monitoring (issue 14) ----------------------------
# src/modal.c and tools/sim/{modes,modal_run}.c ride on the core and simulator
# wildcards, test/test_modal.c and test/test_sim_modes.c on the test wildcard,
# tools/bench/bench_modal.c on the bench wildcard (keys modal_tick_instr,
# modal_solve_instr). Here: the Monte Carlo (20 runs per campaign, not in check).
.PHONY: modal-mc
modal-mc: $(BUILD)/vpms-modal-mc
	$(BUILD)/vpms-modal-mc 20

# The campaign plus time series of one flutter and one three-mode run and
# their plots (frequency and damping against time, sigma bands, truth).
.PHONY: modal-plot
modal-plot: $(BUILD)/vpms-modal-mc
	@mkdir -p $(BUILD)/modal
	$(BUILD)/vpms-modal-mc 20 $(BUILD)/modal
	$(PYTHON) tools/plot_modal.py $(BUILD)/modal

# The modal table for the flight preset: the tracker on the library's own
# dynamic displacement output and on the truth's (the lead may add it to demo).
.PHONY: modal-demo
modal-demo: $(BUILD)/vpms-modal-flight
	$(BUILD)/vpms-modal-flight 1 300

# The tracker's cost on the emulated Cortex-M7 (tools/target/m7_modal_bench.c:
# push, solve, output copy; the QEMU TCG instruction-counting plugin), keys
# m7_modal_* in make bench (BENCH_EXTRA) and make target-bench-modal.
MB_DIR  := $(BUILD)/target/modalb
MB_ELF  := $(BUILD)/target/m7-modal-bench.elf
MB_SRCS := tools/target/m7_modal_bench.c tools/sim/modes.c tools/sim/rng.c
MB_OBJS := $(addprefix $(MB_DIR)/,$(notdir $(MB_SRCS:.c=.o)))
$(MB_DIR)/%.o: $(HDRS) tools/sim/modes.h tools/sim/rng.h
	@mkdir -p $(@D)
	$(XCC) $(HOST_WARN) $(XFLAGS) $(CPPFLAGS) -Itools/sim -Iport/cortexm/mps2 -c $(filter %/$*.c,$(MB_SRCS)) -o $@
$(MB_OBJS): $(MB_SRCS)
$(MB_ELF): $(MB_OBJS) $(BUILD)/target/fw/startup.o $(BUILD)/target/fw/semihost.o $(BUILD)/target/fw/fw_marks.o $(XBUILD)/libvpms.a port/cortexm/mps2/mps2-an500.ld
	$(FW_LINK) $(filter %.o,$^) $(XBUILD)/libvpms.a -lm -o $@
MB_BENCH := $(BUILD)/bench/m7_modal_bench
$(MB_BENCH): tools/target/bench-m7-modal.sh $(MB_ELF) $(BUILD)/target/insn_plugin.so
	@mkdir -p $(@D)
	printf '#!/bin/sh\nexec sh "%s/tools/target/bench-m7-modal.sh" "%s" "$$@"\n' "$(CURDIR)" "$(abspath $(BUILD))" > $@
	chmod +x $@
bench: $(MB_BENCH)
BENCH_EXTRA += $(MB_BENCH)
.PHONY: target-bench-modal
target-bench-modal: $(MB_BENCH)
	@$(MB_BENCH) --report
