# Fault handling and integrity of the core (issue 10): the measured campaign
# of test/test_faults.c (paper and tactical presets, INTEGRITY_SEEDS seeds,
# every fault of the issue's table at 60 s of 100 s). make check runs the
# short version of each scenario (the cmocka tests of the same binary).
INTEGRITY_SEEDS ?= 5
.PHONY: integrity-campaign
integrity-campaign: $(BUILD)/test/test_faults
	@VPMS_FAULT_CAMPAIGN=$(INTEGRITY_SEEDS) $(BUILD)/test/test_faults > $(BUILD)/integrity-campaign.txt; \
	  rc=$$?; cat $(BUILD)/integrity-campaign.txt; exit $$rc
