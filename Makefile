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

# Core: strict C99, no warnings tolerated. Never -ffast-math (defeats NaN checks).
CORE_WARN := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wshadow \
             -Wdouble-promotion -Wstrict-prototypes -Wmissing-prototypes -Werror
# Host programs and tests: C99 and warnings as errors, but without -Wconversion
# (test code mixes ints and doubles freely; the core is where it matters).
HOST_WARN := -std=c99 -Wall -Wextra -Wshadow -Werror
CPPFLAGS  += -Iinclude
HOST_CPPFLAGS := $(CPPFLAGS) -D_POSIX_C_SOURCE=200809L -Itools -Itools/sim -Itest/support -Iport

CORE_SRCS := $(sort $(wildcard src/*.c))
CORE_OBJS := $(CORE_SRCS:src/%.c=$(BUILD)/obj/src/%.o)
SIM_SRCS  := $(sort $(wildcard tools/sim/*.c port/sim/*.c port/posix/*.c))
SIM_OBJS  := $(SIM_SRCS:%.c=$(BUILD)/obj/%.o)
TSUP_SRCS := $(sort $(wildcard test/support/*.c))
TSUP_OBJS := $(TSUP_SRCS:%.c=$(BUILD)/obj/%.o)
TEST_SRCS := $(sort $(wildcard test/test_*.c))
TESTS     := $(TEST_SRCS:test/%.c=$(BUILD)/test/%)
BENCH_SRCS := $(sort $(wildcard tools/bench/bench_*.c))
BENCHES   := $(BENCH_SRCS:tools/bench/%.c=$(BUILD)/bench/%)
HDRS      := $(wildcard include/vpms/*.h)
TOOL_SRCS := $(sort $(wildcard tools/vpms-*.c))
TOOLS     := $(TOOL_SRCS:tools/%.c=$(BUILD)/%)

LIB      := $(BUILD)/libvpms.a
SIMLIB   := $(BUILD)/libvpmssim.a
TSUPLIB  := $(BUILD)/libvpmstest.a
LDLIBS_HOST := -lm
LDLIBS_TEST := -lcmocka -lm

.PHONY: all lib tests check check-asan cross bench demo deps clean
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

check: deps
	@$(MAKE) --no-print-directory cross
	@$(MAKE) --no-print-directory tests
	@sh tools/run-tests.sh $(TESTS)

# Sanitizer build in its own tree so it never mixes objects with the normal one.
check-asan: deps
	@$(MAKE) --no-print-directory BUILD=$(BUILD)/asan \
	  CFLAGS="-O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" \
	  LDFLAGS="-fsanitize=address,undefined" tests
	@ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  sh tools/run-tests.sh $(TESTS:$(BUILD)/%=$(BUILD)/asan/%)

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

# ---- Benchmarks (reports, not tests) -----------------------------------------
bench: $(BENCHES)
	@sh tools/bench.sh $(BUILD) $(BENCHES)

clean:
	rm -rf $(BUILD)
