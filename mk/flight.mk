# Issue 12 (beyond the parked aircraft): the in-flight preset's Monte Carlo in
# `make mc`, the base-rotation campaign as its own target, the short
# base-rotation check in `make check`.

.PHONY: mc-flight mc-base-rotation
mc: mc-flight

mc-flight: $(BUILD)/vpms-sim
	$(BUILD)/vpms-sim --runs 20 --quiet --scenario flight --out $(BUILD)/mc-flight

# Paper preset with a fuselage rotating above the NS attitude rate's Nyquist,
# NS attitude at 10, 50 and 100 Hz (5 runs each; README "Beyond the parked
# aircraft" quotes these).
mc-base-rotation: $(BUILD)/vpms-sim
	for r in 10 50 100; do \
	  $(BUILD)/vpms-sim --runs 5 --quiet --ns-rate $$r --fus-sine 9:0.02,0.02,0.02 --out $(BUILD)/mc-rot9-ns$$r; \
	  $(BUILD)/vpms-sim --runs 5 --quiet --ns-rate $$r --fus-bb 0.1,0.1,0.1 --fus-band 0.5:10 --out $(BUILD)/mc-bb-ns$$r; \
	done

CHECK_BUILD += $(BUILD)/vpms-sim
CHECK_RUN += test/flight/base_rotation.sh
