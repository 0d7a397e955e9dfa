# ---- Faults, fuzzing, coverage (issue 10) -------------------------------------
#   make faults        the fault campaign: paper + tactical, FAULT_SEEDS seeds each
#                      -> build/faults.json and a printed table (tools/faults/vpms-faults.c)
#                      FAULTS_STRICT=1: exit non-zero unless every rule of issue 10 holds
#                      (default: assert finite outputs and faults counted, report the rest)
#   make fuzz          libFuzzer targets (test/fuzz/), FUZZ_SECONDS each (default 10)
#   make coverage      gcovr line + branch coverage of src/ from the cmocka suites
# make check runs test/faults/faults-short.sh (a short campaign, report mode unless
# FAULTS_STRICT=1) and the fuzz corpora once (test/fuzz/fuzz-smoke.sh).
.PHONY: faults fuzz coverage fuzz-build

FAULT_SEEDS ?= 5
FAULT_JOBS  ?= 2
FAULTS_GEN  := $(BUILD)/faults/out_fields.h

$(FAULTS_GEN): include/vpms/vpms.h tools/faults/out-fields.sh
	@mkdir -p $(@D)
	sh tools/faults/out-fields.sh include/vpms/vpms.h > $@.tmp && mv $@.tmp $@

$(BUILD)/vpms-faults: tools/faults/vpms-faults.c $(FAULTS_GEN) $(SIMLIB) $(LIB) $(HDRS) tools/sim/fault.h tools/sim/run.h
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) -I$(BUILD)/faults $< -o $@ $(SIMLIB) $(LIB) $(LDLIBS_HOST)

all: $(BUILD)/vpms-faults
CHECK_BUILD += $(BUILD)/vpms-faults
CHECK_RUN += test/faults/faults-short.sh

faults: $(BUILD)/vpms-faults
	$(BUILD)/vpms-faults --preset paper,tactical --seeds $(FAULT_SEEDS) --jobs $(FAULT_JOBS) \
	  --quiet --json $(BUILD)/faults.json $(if $(filter 1,$(FAULTS_STRICT)),--strict) \
	  > $(BUILD)/faults.txt; rc=$$?; cat $(BUILD)/faults.txt; echo "faults: table in $(BUILD)/faults.txt, data in $(BUILD)/faults.json"; exit $$rc
