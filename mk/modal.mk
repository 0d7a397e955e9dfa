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
