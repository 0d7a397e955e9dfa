# ---- Faults, fuzzing, coverage (issue 10) -------------------------------------
#   make faults        the fault campaign: paper + tactical, FAULT_SEEDS seeds each
#                      -> build/faults.json and a printed table (tools/faults/vpms-faults.c)
#                      FAULTS_STRICT=1: exit non-zero unless every rule of issue 10 holds
#                      (default: assert finite outputs and faults counted, report the rest)
#   make fuzz          libFuzzer targets (test/fuzz/), FUZZ_SECONDS each (default 10)
#   make coverage      gcovr line + branch coverage of src/ from the cmocka suites
# make check runs test/faults/faults-short.sh (a short campaign, every rule asserted
# but recovery5 unless FAULTS_STRICT=1) and the fuzz corpora once (test/fuzz/fuzz-smoke.sh).
.PHONY: faults fuzz coverage fuzz-build

FAULT_SEEDS ?= 5
FAULT_JOBS  ?= 2
FAULTS_GEN  := $(BUILD)/faults/out_fields.h

$(FAULTS_GEN): include/vpms/vpms.h tools/faults/out-fields.sh
	@mkdir -p $(@D)
	sh tools/faults/out-fields.sh include/vpms/vpms.h > $@.tmp && mv $@.tmp $@

$(BUILD)/vpms-faults: tools/faults/vpms-faults.c $(FAULTS_GEN) $(SIMLIB) $(LIB) $(HDRS) tools/sim/fault.h tools/sim/run.h tools/sim/judge.h
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) -I$(BUILD)/faults $< -o $@ $(SIMLIB) $(LIB) $(LDLIBS_HOST)

all: $(BUILD)/vpms-faults
CHECK_BUILD += $(BUILD)/vpms-faults
CHECK_RUN += test/faults/faults-short.sh

faults: $(BUILD)/vpms-faults
	$(BUILD)/vpms-faults --preset paper,tactical --seeds $(FAULT_SEEDS) --jobs $(FAULT_JOBS) \
	  --quiet --json $(BUILD)/faults.json $(if $(filter 1,$(FAULTS_STRICT)),--strict) \
	  > $(BUILD)/faults.txt; rc=$$?; cat $(BUILD)/faults.txt; echo "faults: table in $(BUILD)/faults.txt, data in $(BUILD)/faults.json"; exit $$rc

# ---- libFuzzer (clang, ASan + UBSan) -------------------------------------------
# Targets test/fuzz/fuzz_*.c; committed seed corpora test/fuzz/corpus/<target>/;
# the growing working corpus lives in $(BUILD)/fuzz/corpus/<target>/.
#   make fuzz FUZZ_SECONDS=N          each target N s (default 10)
#   make fuzz FUZZ_TARGETS="fuzz_can" a subset
# Sources are compiled into each target with the fuzzer's instrumentation.
FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 10
FUZZ_FLAGS   := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
                -fno-omit-frame-pointer
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_ALL     := $(patsubst test/fuzz/%.c,%,$(sort $(wildcard test/fuzz/fuzz_*.c)))
FUZZ_TARGETS ?= $(FUZZ_ALL)
FUZZ_BINS    := $(FUZZ_ALL:%=$(FUZZ_DIR)/%)
FUZZ_SIM     := $(filter-out tools/sim/sim_port.c tools/sim/run.c tools/sim/cli.c tools/sim/cfgwrite.c tools/sim/fault.c,$(sort $(wildcard tools/sim/*.c)))
FUZZ_CPP     := $(HOST_CPPFLAGS)

# The core and simulator sources are compiled once into fuzz-instrumented
# objects (fuzzer-no-link) shared by the targets.
FUZZ_OBJ_FLAGS := $(subst -fsanitize=fuzzer,-fsanitize=fuzzer-no-link,$(FUZZ_FLAGS))
FUZZ_CORE_OBJS := $(CORE_SRCS:src/%.c=$(FUZZ_DIR)/obj/src/%.o)
FUZZ_SIM_OBJS  := $(FUZZ_SIM:tools/sim/%.c=$(FUZZ_DIR)/obj/sim/%.o)
$(FUZZ_DIR)/obj/src/%.o: src/%.c $(HDRS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_OBJ_FLAGS) $(FUZZ_CPP) -c $< -o $@
$(FUZZ_DIR)/obj/sim/%.o: tools/sim/%.c $(HDRS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_OBJ_FLAGS) $(FUZZ_CPP) -c $< -o $@

$(FUZZ_DIR)/fuzz_can: test/fuzz/fuzz_can.c $(FUZZ_CORE_OBJS) $(HDRS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(FUZZ_CPP) $< $(FUZZ_CORE_OBJS) -o $@ -lm
$(FUZZ_DIR)/fuzz_config: test/fuzz/fuzz_config.c $(FUZZ_CORE_OBJS) $(FUZZ_SIM_OBJS) $(HDRS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(FUZZ_CPP) $< $(FUZZ_CORE_OBJS) $(FUZZ_SIM_OBJS) -o $@ -lm
$(FUZZ_DIR)/fuzz_steps: test/fuzz/fuzz_steps.c $(FUZZ_CORE_OBJS) $(FUZZ_SIM_OBJS) $(HDRS)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(FUZZ_CPP) $< $(FUZZ_CORE_OBJS) $(FUZZ_SIM_OBJS) -o $@ -lm
$(FUZZ_DIR)/fuzz_lcm: test/fuzz/fuzz_lcm.c port/lcm/lcm_msgs.c $(FUZZ_CORE_OBJS) $(HDRS) $(LCM_GEN)/.stamp
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) $(LCM_CPPFLAGS) $< port/lcm/lcm_msgs.c $(LCM_GEN_C) $(FUZZ_CORE_OBJS) -o $@ $(LCM_PKG_LIBS) -lm

fuzz-build: $(FUZZ_BINS)

fuzz: deps fuzz-build
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_DIR)/corpus/$$t; \
	  echo "== $$t ($(FUZZ_SECONDS) s)"; \
	  $(FUZZ_DIR)/$$t -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    $(FUZZ_DIR)/corpus/$$t test/fuzz/corpus/$$t > $(FUZZ_DIR)/$$t.log 2>&1; rc=$$?; \
	  grep -E 'stat::number_of_executed_units|stat::peak_rss|SUMMARY|ERROR' $(FUZZ_DIR)/$$t.log; \
	  if [ $$rc -ne 0 ]; then echo "$$t: FAILED (rc $$rc), see $(FUZZ_DIR)/$$t.log and crash-*"; exit 1; fi; \
	done

# make check: every committed corpus input once, through each target (a few seconds).
# Without clang it skips loudly.
ifneq ($(shell command -v $(FUZZ_CC) 2>/dev/null),)
CHECK_BUILD += fuzz-build
endif
CHECK_RUN += test/fuzz/fuzz-smoke.sh

# ---- Coverage of src/ from the cmocka suites (gcovr) ----------------------------
# Own tree $(BUILD)/cov (-O0 --coverage); writes $(BUILD)/coverage.txt (per file,
# lines) and $(BUILD)/coverage-branches.txt (per file, branches with the
# uncovered lines), prints the summary.
COV_BUILD := $(BUILD)/cov
coverage: deps
	@$(MAKE) --no-print-directory BUILD=$(COV_BUILD) CFLAGS="-O0 -g --coverage" $(TESTS:$(BUILD)/%=$(COV_BUILD)/%)
	@find $(COV_BUILD) -name '*.gcda' -delete
	@BUILD=$(COV_BUILD) sh tools/run-tests.sh $(TESTS:$(BUILD)/%=$(COV_BUILD)/%) | tail -n 1
	@gcovr -r . $(COV_BUILD)/obj/src --filter 'src/' --txt $(BUILD)/coverage.txt
	@gcovr -r . $(COV_BUILD)/obj/src --filter 'src/' --branches --txt $(BUILD)/coverage-branches.txt
	@gcovr -r . $(COV_BUILD)/obj/src --filter 'src/' --print-summary -o /dev/null
	@echo "coverage: per file in $(BUILD)/coverage.txt (lines), $(BUILD)/coverage-branches.txt (branches)"
