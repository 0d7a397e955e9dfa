# vpms build. Out-of-tree into $(BUILD); CC, CFLAGS, CROSS_COMPILE overridable.
#
#   make            core library + host tools
#   make check      deps, cross build + no-heap check, every cmocka test
#   make check-asan the tests under -fsanitize=address,undefined
#   make cross      Cortex-M7 build of the core, sizes, forbidden-symbol check
#   make bench      callgrind instruction counts -> build/bench.json
#   make demo       the paper scenario (issue 5)
#   make deps       install (as root) or name the Debian packages needed

BUILD         ?= build
CC            ?= cc
AR            ?= ar
CFLAGS        ?= -O2 -g
CROSS_COMPILE ?= arm-none-eabi-

# Core: strict C99, no warnings tolerated. No fast-math flags: they defeat NaN checks.
CORE_WARN := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wshadow \
             -Wdouble-promotion -Wstrict-prototypes -Wmissing-prototypes -Werror
# Host programs and tests: C99 and warnings as errors, but without -Wconversion
# (test code mixes ints and doubles freely; the core is where it matters).
HOST_WARN := -std=c99 -Wall -Wextra -Wshadow -Werror
CPPFLAGS  += -Iinclude
HOST_CPPFLAGS := $(CPPFLAGS) -D_POSIX_C_SOURCE=200809L -Itools -Itools/sim -Itest/support -Iport

CORE_SRCS := $(sort $(wildcard src/*.c))
CORE_OBJS := $(CORE_SRCS:src/%.c=$(BUILD)/obj/src/%.o)
SIM_SRCS  := $(sort $(wildcard tools/sim/*.c port/posix/*.c))
SIM_OBJS  := $(SIM_SRCS:%.c=$(BUILD)/obj/%.o)
TSUP_SRCS := $(sort $(wildcard test/support/*.c))
TSUP_OBJS := $(TSUP_SRCS:%.c=$(BUILD)/obj/%.o)
TEST_SRCS := $(sort $(wildcard test/test_*.c))
TESTS     := $(TEST_SRCS:test/%.c=$(BUILD)/test/%)
BENCH_SRCS := $(sort $(wildcard tools/bench/bench_*.c))
BENCHES   := $(BENCH_SRCS:tools/bench/%.c=$(BUILD)/bench/%)
HDRS      := $(wildcard include/vpms/*.h src/*.h)
TOOL_SRCS := $(sort $(wildcard tools/vpms-*.c))
TOOLS     := $(TOOL_SRCS:tools/%.c=$(BUILD)/%)

LIB      := $(BUILD)/libvpms.a
SIMLIB   := $(BUILD)/libvpmssim.a
TSUPLIB  := $(BUILD)/libvpmstest.a
LDLIBS_HOST := -lm
LDLIBS_TEST := -lcmocka -lm

.PHONY: all lib tests check check-asan cross bench demo mc deps clean
all: lib $(SIMLIB) $(TOOLS)

lib: $(LIB)

$(BUILD)/obj/src/%.o: src/%.c $(HDRS) include/vpms/*.h
	@mkdir -p $(@D)
	$(CC) $(CORE_WARN) $(CFLAGS) $(CPPFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.c $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) -c $< -o $@

$(LIB): $(CORE_OBJS)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(SIMLIB): $(SIM_OBJS) | $(LIB)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(TSUPLIB): $(TSUP_OBJS)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/test/%: test/%.c $(LIB) $(SIMLIB) $(TSUPLIB) $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(TSUPLIB) $(SIMLIB) $(LIB) $(LDLIBS_TEST)

$(BUILD)/bench/%: tools/bench/%.c $(LIB) $(SIMLIB) $(TSUPLIB) $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(TSUPLIB) $(SIMLIB) $(LIB) $(LDLIBS_HOST)

$(BUILD)/vpms-%: tools/vpms-%.c $(LIB) $(SIMLIB) $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(SIMLIB) $(LIB) $(LDLIBS_HOST)

tests: $(TESTS) $(TOOLS)

deps:
	@sh tools/deps.sh

# mk/*.mk (included at the end) extend check without editing this rule:
#   CHECK_BUILD += targets built before the tests run
#   CHECK_RUN   += cmocka binaries or *.sh scripts for tools/run-tests.sh
# The work runs in a sub-make: its Makefile is read after deps installed the
# packages, so conditionals on them (mk/faults.mk: clang -> fuzz-build) see them.
check: deps
	@$(MAKE) --no-print-directory check-installed

.PHONY: check-installed
check-installed:
	@$(MAKE) --no-print-directory cross
	@$(MAKE) --no-print-directory tests lcm-tests can-dbc-check can-vm $(CHECK_BUILD)
	@BUILD=$(BUILD) sh tools/run-tests.sh $(TESTS) $(LCM_TESTS) $(LCM_SCRIPTS) test/can/qemu-test.sh $(CHECK_RUN)

# Sanitizer build in its own tree so it never mixes objects with the normal one.
# (The shell-driven LCM/CAN end-to-end tests stay in `check`: under ASan the
# runner is too slow for real-time streams.)
check-asan: deps
	@$(MAKE) --no-print-directory BUILD=$(BUILD)/asan \
	  CFLAGS="-O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" \
	  LDFLAGS="-fsanitize=address,undefined" tests lcm-tests
	@ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  sh tools/run-tests.sh $(TESTS:$(BUILD)/%=$(BUILD)/asan/%) $(LCM_TESTS:$(BUILD)/%=$(BUILD)/asan/%)

# ---- Cortex-M7 cross build of the core ---------------------------------------
XCC      := $(CROSS_COMPILE)gcc
XAR      := $(CROSS_COMPILE)ar
XBUILD   := $(BUILD)/cortex-m7
XFLAGS   := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 \
            -ffunction-sections -fdata-sections -fno-math-errno
XOBJS    := $(CORE_SRCS:src/%.c=$(XBUILD)/obj/%.o)
# Footprint units: instantiate the static state the firmware would hold.
XFOOT_SRCS := $(sort $(wildcard port/cortexm/*.c))
XFOOT_OBJS := $(XFOOT_SRCS:port/cortexm/%.c=$(XBUILD)/port/%.o)

$(XBUILD)/obj/%.o: src/%.c $(HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -c $< -o $@

$(XBUILD)/port/%.o: port/cortexm/%.c $(HDRS)
	@mkdir -p $(@D)
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -c $< -o $@

$(XBUILD)/libvpms.a: $(XOBJS)
	rm -f $@ && $(XAR) rcs $@ $^

cross: $(XBUILD)/libvpms.a $(XFOOT_OBJS)
	@sh tools/cross-report.sh $(CROSS_COMPILE) $(XOBJS) -- $(XFOOT_OBJS)
	@$(MAKE) --no-print-directory cross-lcm

# ---- The paper scenario (issue 5) ---------------------------------------------
# Debian's python3 (the deps step installs matplotlib for it; a PATH python3 may
# be another interpreter without it).
PYTHON   ?= /usr/bin/python3
DEMO_OUT ?= out

demo: deps
	@$(MAKE) --no-print-directory $(BUILD)/vpms-sim
	$(BUILD)/vpms-sim --scenario paper --seed 1 --duration 300 --runs 1 --correction closed --out $(DEMO_OUT)
	$(PYTHON) tools/plot_sim.py $(DEMO_OUT)
	@echo "demo: plots like the paper's Figs. 2-5 in $(DEMO_OUT)/fig*.png; data in $(DEMO_OUT)/errors.csv, $(DEMO_OUT)/estimates.csv, $(DEMO_OUT)/summary.json"
	@echo "demo: the flight preset (issue 12) with the modal tracker attached (issue 14), 300 s:"
	@mkdir -p $(DEMO_OUT)/flight
	@$(BUILD)/vpms-sim --scenario flight --seed 1 --duration 300 --quiet --out $(DEMO_OUT)/flight > $(DEMO_OUT)/flight/run.txt
	@sed -n '/^vpms-sim: scenario/,/^NEES mean/p' $(DEMO_OUT)/flight/run.txt
	@sed -n '/^modal tracker/,/^$$/p' $(DEMO_OUT)/flight/run.txt
	@$(PYTHON) tools/plot_sim.py $(DEMO_OUT)/flight
	@$(PYTHON) tools/plot_modal.py $(DEMO_OUT)/flight/modes.csv
	@echo "demo: flight plots in $(DEMO_OUT)/flight/fig*.png, the whole report in $(DEMO_OUT)/flight/run.txt"
	@echo "demo: modal data in $(DEMO_OUT)/flight/modes.csv, $(DEMO_OUT)/flight/modes.png and the \"modes\" of $(DEMO_OUT)/flight/summary.json"

# Monte Carlo of the issue's targets (20 runs each).
mc: $(BUILD)/vpms-sim
	$(BUILD)/vpms-sim --runs 20 --quiet --out $(BUILD)/mc-paper
	$(BUILD)/vpms-sim --runs 20 --quiet --scenario tactical --out $(BUILD)/mc-tactical
	$(BUILD)/vpms-sim --runs 20 --quiet --correction open --out $(BUILD)/mc-open

# ---- Benchmarks (reports, not tests) -----------------------------------------
# (LCM_BENCH is defined in the LCM section below; it is added as a
# prerequisite there, since prerequisites expand when the rule is read.)
# BENCH_EXTRA (mk/*.mk): more bench-protocol binaries (tools/bench/bench.h).
bench: $(BENCHES)
	@sh tools/bench.sh $(BUILD) $(BENCHES) $(LCM_BENCH) $(BENCH_EXTRA)

clean:
	rm -rf $(BUILD)

# ---- LCM (issue 6) ----
# Message types port/lcm/types/*.lcm -> lcm-gen C into $(BUILD)/lcm (never
# committed), compiled WITHOUT -Werror (the generated C has -Wpedantic
# warnings). The LCM port, streamer and tools link $(BUILD)/libvpmslcm.a and
# pkg-config's lcm (needs libglib2.0-dev). Nothing here is under the wildcards
# above, so builds without LCM installed are unaffected.
#   make lcm-tools   vpms-bench, vpms-log2csv (vpms-sim --lcm streams)
#   make lcm-check   LCM tests (memq round trips, port, UDP end to end, replay)
#   make cross-lcm   no-pubsub output/health encode+decode for Cortex-M7, no heap
#   make bench-lcm   message rate and latency -> build/bench.json keys lcm_*
#   make lcm-spy     Java type jar + lcm-spy on the types
LCM_TYPES     := $(sort $(wildcard port/lcm/types/*.lcm))
LCM_GEN       := $(BUILD)/lcm/gen
LCM_GEN_C     := $(LCM_TYPES:port/lcm/types/%.lcm=$(LCM_GEN)/vpms_%.c)
LCM_GEN_OBJS  := $(LCM_GEN_C:%.c=%.o)
LCM_PKG_CFLAGS := $(shell pkg-config --cflags lcm 2>/dev/null)
LCM_PKG_LIBS  := $(shell pkg-config --libs lcm 2>/dev/null || echo -llcm)
LCM_CPPFLAGS  := $(HOST_CPPFLAGS) -I$(LCM_GEN) $(LCM_PKG_CFLAGS)
# port/lcm is what a real bench links; tools/lcm/lcm_{ref,stream} need the simulator.
LCM_PORT_SRCS := $(sort $(wildcard port/lcm/*.c))
LCM_SIMIO_SRCS := tools/lcm/lcm_ref.c tools/lcm/lcm_stream.c
LCM_PORT_OBJS := $(LCM_PORT_SRCS:port/lcm/%.c=$(BUILD)/lcm/obj/%.o) $(LCM_SIMIO_SRCS:tools/lcm/%.c=$(BUILD)/lcm/obj/%.o)
LCM_PORT_HDRS := $(wildcard port/lcm/*.h tools/lcm/*.h)
LCMLIB        := $(BUILD)/libvpmslcm.a
LCM_PROGS     := $(BUILD)/vpms-bench $(BUILD)/vpms-log2csv $(BUILD)/vpms-sim
LCM_TEST_SRCS := $(sort $(wildcard test/lcm/test_*.c))
LCM_TESTS     := $(LCM_TEST_SRCS:test/lcm/%.c=$(BUILD)/lcm/test/%)
LCM_SCRIPTS   := $(sort $(wildcard test/lcm/*.sh))

.PHONY: lcm-gen lcm-tools lcm-tests lcm-check cross-lcm bench-lcm lcm-spy lcm-jar

lcm-gen: $(LCM_GEN)/.stamp
$(LCM_GEN)/.stamp: $(LCM_TYPES)
	@mkdir -p $(LCM_GEN)
	lcm-gen -c --c-cpath $(LCM_GEN) --c-hpath $(LCM_GEN) $(LCM_TYPES)
	@touch $@
$(LCM_GEN_C): $(LCM_GEN)/.stamp

$(LCM_GEN)/%.o: $(LCM_GEN)/%.c $(LCM_GEN)/.stamp
	$(CC) -std=c99 $(CFLAGS) $(LCM_PKG_CFLAGS) -I$(LCM_GEN) -c $< -o $@

$(BUILD)/lcm/obj/%.o: port/lcm/%.c $(LCM_PORT_HDRS) $(HDRS) $(LCM_GEN)/.stamp
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) -c $< -o $@
$(BUILD)/lcm/obj/%.o: tools/lcm/%.c $(LCM_PORT_HDRS) $(HDRS) $(LCM_GEN)/.stamp
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) -c $< -o $@

$(LCMLIB): $(LCM_GEN_OBJS) $(LCM_PORT_OBJS)
	rm -f $@ && $(AR) rcs $@ $^

LCM_LINK = $(LCMLIB) $(SIMLIB) $(LIB) $(LCM_PKG_LIBS) -lm
$(BUILD)/vpms-bench: tools/lcm/vpms-bench.c $(LCMLIB) $(BUILD)/libvpmscan.a $(SIMLIB) $(LIB) $(LCM_PORT_HDRS) $(HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) $< -o $@ $(LDFLAGS) $(BUILD)/libvpmscan.a $(LCM_LINK)
$(BUILD)/vpms-log2csv: tools/lcm/vpms-log2csv.c $(LCMLIB) $(SIMLIB) $(LIB) $(LCM_PORT_HDRS) $(HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) $< -o $@ $(LDFLAGS) $(LCM_LINK)

$(BUILD)/lcm/test/%: test/lcm/%.c $(LCMLIB) $(SIMLIB) $(TSUPLIB) $(LIB) $(LCM_PORT_HDRS) $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) $< -o $@ $(LDFLAGS) $(LCMLIB) $(TSUPLIB) $(SIMLIB) $(LIB) $(LCM_PKG_LIBS) -lcmocka -lm

# vpms-sim streams over LCM (--lcm) or puts frames on a CAN bus (--can);
# explicit rule: wins over vpms-%. CANLIB and CAN_HDRS are defined below.
$(BUILD)/vpms-sim: tools/vpms-sim.c $(LCMLIB) $(BUILD)/libvpmscan.a $(SIMLIB) $(LIB) $(LCM_PORT_HDRS) $(HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) -DVPMS_WITH_LCM $< -o $@ $(LDFLAGS) $(BUILD)/libvpmscan.a $(LCM_LINK)

lcm-tools: $(LCM_PROGS)
lcm-tests: $(LCM_TESTS) $(LCM_PROGS) $(TOOLS)

# The lead adds lcm-check to `check` (after `tests`).
lcm-check: lcm-tests
	@sh tools/run-tests.sh $(LCM_TESTS)
	@for s in $(LCM_SCRIPTS); do sh $$s $(BUILD) || exit 1; done

# Firmware telemetry: the output and health messages generated with
# --c-no-pubsub, cross-compiled, linked with --gc-sections into an image that
# encodes and decodes them; it must not reference the heap or stdio.
LCM_NP        := $(BUILD)/lcm-nopubsub
LCM_NP_TYPES  := $(addprefix port/lcm/types/,output_msg_t.lcm health_msg_t.lcm \
                   filter_health_msg_t.lcm sensor_health_msg_t.lcm)
LCM_NP_C      := $(LCM_NP_TYPES:port/lcm/types/%.lcm=$(LCM_NP)/vpms_%.c)
LCM_NP_OBJS   := $(LCM_NP_C:%.c=%.o) $(LCM_NP)/telemetry_m7.o
$(LCM_NP)/.stamp: $(LCM_NP_TYPES)
	@mkdir -p $(LCM_NP)/lcm
	lcm-gen -c --c-no-pubsub --c-cpath $(LCM_NP) --c-hpath $(LCM_NP) $(LCM_NP_TYPES)
	cp "$$(pkg-config --variable=includedir lcm 2>/dev/null || echo /usr/include)/lcm/lcm_coretypes.h" $(LCM_NP)/lcm/
	@touch $@
$(LCM_NP_C): $(LCM_NP)/.stamp
$(LCM_NP)/%.o: $(LCM_NP)/%.c $(LCM_NP)/.stamp
	$(XCC) -std=c99 $(XFLAGS) -I$(LCM_NP) -c $< -o $@
$(LCM_NP)/telemetry_m7.o: port/lcm/cross/telemetry_m7.c $(LCM_NP)/.stamp
	$(XCC) $(CORE_WARN) $(XFLAGS) $(CPPFLAGS) -isystem $(LCM_NP) -c $< -o $@
$(LCM_NP)/telemetry_m7.elf: $(LCM_NP_OBJS)
	$(XCC) $(XFLAGS) -nostartfiles --specs=nosys.specs -Wl,--gc-sections \
	  -Wl,-e,vpms_telemetry_selftest $^ -o $@
cross-lcm: $(LCM_NP)/telemetry_m7.elf
	@sh port/lcm/cross/check-nopubsub.sh $(CROSS_COMPILE) $<

# bench.sh protocol wrapper: the lead adds $(LCM_BENCH) to the bench rule's
# prerequisites and to its tools/bench.sh command line.
LCM_BENCH := $(BUILD)/bench/lcm_bench
$(LCM_BENCH): tools/lcm/bench-lcm.sh $(LCM_PROGS)
	@mkdir -p $(@D)
	printf '#!/bin/sh\nexec sh "%s/tools/lcm/bench-lcm.sh" "%s" "$$@"\n' "$(CURDIR)" "$(abspath $(BUILD))" > $@
	chmod +x $@
bench: $(LCM_BENCH)
bench-lcm: $(LCM_BENCH)
	@$(LCM_BENCH) --report

# Java type jar for lcm-spy (Debian's wrapper passes -Xincgc, which Java 17
# rejects: start lcm.spy.Spy directly).
LCM_JAVA_CP := /usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar
lcm-jar: $(BUILD)/lcm/vpms_types.jar
$(BUILD)/lcm/vpms_types.jar: $(LCM_TYPES)
	@rm -rf $(BUILD)/lcm/java && mkdir -p $(BUILD)/lcm/java/src $(BUILD)/lcm/java/classes
	lcm-gen -j --jpath $(BUILD)/lcm/java/src $(LCM_TYPES)
	javac -nowarn -cp /usr/share/java/lcm.jar -d $(BUILD)/lcm/java/classes $$(find $(BUILD)/lcm/java/src -name '*.java')
	jar cf $@ -C $(BUILD)/lcm/java/classes .
lcm-spy: lcm-jar
	CLASSPATH=$(BUILD)/lcm/vpms_types.jar java -Djava.net.preferIPv4Stack=true -Xmx128m \
	  -cp $(LCM_JAVA_CP):$(BUILD)/lcm/vpms_types.jar lcm.spy.Spy $(if $(LCM_URL),--lcm-url=$(LCM_URL))

# Python types for tools/plot_lcm.py (lcm-gen -p, package vpms) and its pinned
# venv ($(BUILD)/venv, tools/venv.sh; tools/deps.sh also makes it):
#   make lcm-py   $(BUILD)/lcm/py/vpms/*.py
#   make venv     $(BUILD)/venv from tools/requirements-plot.txt
#   $(BUILD)/venv/bin/python tools/plot_lcm.py LOG --types $(BUILD)/lcm/py --out DIR
.PHONY: lcm-py venv
LCM_PY := $(BUILD)/lcm/py
lcm-py: $(LCM_PY)/.stamp
$(LCM_PY)/.stamp: $(LCM_TYPES)
	@rm -rf $(LCM_PY) && mkdir -p $(LCM_PY)
	lcm-gen -p --ppath $(LCM_PY) $(LCM_TYPES)
	@touch $@
lcm-tests: lcm-py
venv:
	@sh tools/venv.sh $(BUILD)/venv

# ---- SocketCAN (issue 7) ----
# The codec is src/cancodec.c (in libvpms, cross-compiled with the core).
# port/socketcan/*.c (Linux port: runner + raw sockets) and tools/can/can_*.c
# (scenario producer and consumer logic) -> libvpmscan.a (host only).
# Programs: vpms-can-sim (frames on a bus), vpms-can-run (lockstep consumer /
# offline digest), vpms-can-dbc (prints port/socketcan/vpms.dbc); static copies
# in $(BUILD)/can-vm/ for the QEMU real-kernel test (test/can/qemu-test.sh).
CAN_SRCS  := $(sort $(wildcard port/socketcan/*.c) $(wildcard tools/can/can_*.c))
CAN_OBJS  := $(CAN_SRCS:%.c=$(BUILD)/obj/%.o)
CAN_HDRS  := $(wildcard port/socketcan/*.h tools/can/*.h)
CANLIB    := $(BUILD)/libvpmscan.a
CAN_TOOLS := $(BUILD)/vpms-can-sim $(BUILD)/vpms-can-run $(BUILD)/vpms-can-dbc
CAN_VM    := $(BUILD)/can-vm/vpms-sim $(BUILD)/can-vm/vpms-can-sim $(BUILD)/can-vm/vpms-can-run
CAN_TESTS := $(BUILD)/test/test_cancodec $(BUILD)/test/test_can_runner
CAN_LINK   = $(CANLIB) $(SIMLIB) $(LIB) $(LDLIBS_HOST)

.PHONY: check-can can-vm can-dbc-check
all: $(CAN_TOOLS)
tests: $(CAN_TOOLS)

$(CAN_OBJS): $(CAN_HDRS)

$(CANLIB): $(CAN_OBJS)
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^

$(BUILD)/vpms-can-sim: tools/can/vpms-can-sim.c $(CANLIB) $(LIB) $(SIMLIB) $(HDRS) $(CAN_HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(CAN_LINK)

$(BUILD)/vpms-can-run: tools/can/vpms-can-run.c $(CANLIB) $(LIB) $(SIMLIB) $(HDRS) $(CAN_HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(CAN_LINK)

$(BUILD)/vpms-can-dbc: tools/can/vpms-can-dbc.c $(LIB) $(HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(LIB)

# Explicit rules win over the test/bench pattern rules: these link libvpmscan.
$(BUILD)/test/test_can_runner: test/test_can_runner.c $(CANLIB) $(LIB) $(SIMLIB) $(TSUPLIB) $(HDRS) $(CAN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(TSUPLIB) $(CANLIB) $(SIMLIB) $(LIB) $(LDLIBS_TEST)

$(BUILD)/bench/bench_can: tools/bench/bench_can.c $(CANLIB) $(LIB) $(SIMLIB) $(TSUPLIB) $(HDRS) $(CAN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< -o $@ $(TSUPLIB) $(CANLIB) $(SIMLIB) $(LIB) $(LDLIBS_HOST)

# Static binaries for the VM (no libc in the initramfs beyond can-utils' own).
$(BUILD)/can-vm/vpms-can-%: tools/can/vpms-can-%.c $(CAN_SRCS) $(CORE_SRCS) $(SIM_SRCS) $(HDRS) $(CAN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) -O2 $(HOST_CPPFLAGS) -static $< $(CAN_SRCS) $(CORE_SRCS) $(SIM_SRCS) -o $@ -lm

# vpms-sim for the VM: --can without LCM (VPMS_WITH_LCM unset), static.
$(BUILD)/can-vm/vpms-sim: tools/vpms-sim.c $(CAN_SRCS) $(CORE_SRCS) $(SIM_SRCS) $(HDRS) $(CAN_HDRS)
	@mkdir -p $(@D)
	$(CC) $(HOST_WARN) -O2 $(HOST_CPPFLAGS) -static $< $(CAN_SRCS) $(CORE_SRCS) $(SIM_SRCS) -o $@ -lm

can-vm: $(CAN_VM)

# The DBC file is generated from the codec's table; the committed copy must match.
can-dbc-check: $(BUILD)/vpms-can-dbc
	@$(BUILD)/vpms-can-dbc | cmp -s - port/socketcan/vpms.dbc || \
	  { echo "port/socketcan/vpms.dbc is stale: $(BUILD)/vpms-can-dbc > port/socketcan/vpms.dbc"; exit 1; }

# Host codec + runner tests, then the real-kernel test in QEMU (skips loudly
# when QEMU or the kernel package cannot be had).
check-can: $(CAN_TESTS) can-dbc-check can-vm
	@sh tools/run-tests.sh $(CAN_TESTS)
	@sh test/can/qemu-test.sh $(BUILD)

# ---- Modules: one file per topic (target, faults, install, ...) ----------------
# Each may add rules and extend CHECK_BUILD, CHECK_RUN, BENCH_EXTRA.
-include $(sort $(wildcard mk/*.mk))
