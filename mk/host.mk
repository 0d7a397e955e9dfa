# ---- Install, pkg-config, version (issue 13) -----------------------------------
#   make install PREFIX=/usr/local DESTDIR=   headers, libvpms.a, vpms.pc, host
#                 tools (bin/), LCM types and the DBC (share/vpms/)
#   make uninstall PREFIX=... DESTDIR=...
# vpms.pc carries the build options (-DVPMS_QUEUE_LEN=... from CPPFLAGS):
# compile applications with `pkg-config --cflags --libs vpms`.
PREFIX  ?= /usr/local
DESTDIR ?=
INSTALL ?= install
HOST_PC := $(BUILD)/vpms.pc
HOST_BIN_TOOLS = $(sort $(TOOLS) $(LCM_PROGS) $(CAN_TOOLS) $(filter-out $(BUILD)/vpms-noise,$(HOST_TOOLS)))
HOST_SCRIPTS = tools/plot_lcm.py

.PHONY: install uninstall $(HOST_PC)
$(HOST_PC): tools/gen-pc.sh
	@mkdir -p $(@D)
	sh tools/gen-pc.sh "$(PREFIX)" "$(CC)" "$(filter -D% -U%,$(CPPFLAGS) $(CFLAGS))" > $@.tmp && mv $@.tmp $@

install: $(LIB) $(HOST_BIN_TOOLS) $(HOST_PC)
	$(INSTALL) -d $(DESTDIR)$(PREFIX)/include/vpms $(DESTDIR)$(PREFIX)/lib/pkgconfig \
	  $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/vpms/lcm
	$(INSTALL) -m 644 $(HDRS) $(DESTDIR)$(PREFIX)/include/vpms/
	$(INSTALL) -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/
	$(INSTALL) -m 644 $(HOST_PC) $(DESTDIR)$(PREFIX)/lib/pkgconfig/vpms.pc
	$(INSTALL) -m 755 $(HOST_BIN_TOOLS) $(DESTDIR)$(PREFIX)/bin/
	$(INSTALL) -m 755 $(HOST_SCRIPTS) $(DESTDIR)$(PREFIX)/bin/
	$(INSTALL) -m 755 tools/vpms_noise.py $(DESTDIR)$(PREFIX)/bin/vpms-noise
	$(INSTALL) -m 644 $(LCM_TYPES) $(DESTDIR)$(PREFIX)/share/vpms/lcm/
	$(INSTALL) -m 644 port/socketcan/vpms.dbc tools/requirements-plot.txt $(DESTDIR)$(PREFIX)/share/vpms/

uninstall:
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/include/vpms/,$(notdir $(HDRS)))
	rm -f $(DESTDIR)$(PREFIX)/lib/libvpms.a $(DESTDIR)$(PREFIX)/lib/pkgconfig/vpms.pc
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/bin/,$(notdir $(HOST_BIN_TOOLS) $(HOST_SCRIPTS)) vpms-noise)
	rm -rf $(DESTDIR)$(PREFIX)/share/vpms
	-rmdir $(DESTDIR)$(PREFIX)/include/vpms 2>/dev/null


# ---- Configuration file (INI via Debian's libinih; host side only) -------------
#   vpms-config --write-default FILE | --check FILE | --print FILE
CFGFILE_SRCS := tools/config/cfgfile.c
CFGFILE_HDRS := tools/config/cfgfile.h include/vpms/config_table.h
INIH_LIBS    := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
HOST_TOOLS   += $(BUILD)/vpms-config
all: $(BUILD)/vpms-config
tests: $(BUILD)/vpms-config
$(BUILD)/vpms-config: tools/config/vpms-config.c $(CFGFILE_SRCS) $(CFGFILE_HDRS) $(SIMLIB) $(LIB) $(HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(HOST_CPPFLAGS) $< $(CFGFILE_SRCS) -o $@ $(SIMLIB) $(LIB) $(INIH_LIBS) -lm
CHECK_RUN += test/host/config-file.sh

# The install test: install into a temporary prefix, build a small program with
# pkg-config alone, run it; build it again with another VPMS_QUEUE_LEN and see
# vpms_init refuse (test/install/install-test.sh).
CHECK_RUN += test/install/install-test.sh

# vpms-can-dbc uses the shared CLI code (tools/sim/cli.c, in libvpmssim.a).
$(BUILD)/vpms-can-dbc: $(SIMLIB)
$(BUILD)/vpms-can-dbc: LIB = $(SIMLIB) $(BUILD)/libvpms.a

# CLI conventions over every tool (test/host/cli.sh).
CHECK_BUILD += $(LCM_PROGS) $(CAN_TOOLS) $(HOST_TOOLS)
CHECK_RUN += test/host/cli.sh

# ---- vpms-noise: Allan deviation noise identification (Python, pinned venv) ----
# $(BUILD)/vpms-noise runs tools/vpms_noise.py with $(BUILD)/venv's python;
# installed as bin/vpms-noise (needs python3 with numpy, scipy, matplotlib,
# allantools: the pins of tools/requirements-plot.txt).
HOST_TOOLS += $(BUILD)/vpms-noise
all: $(BUILD)/vpms-noise
tests: $(BUILD)/vpms-noise
$(BUILD)/vpms-noise: tools/vpms_noise.py
	@mkdir -p $(@D)
	printf '#!/bin/sh\nPY="%s/venv/bin/python"; [ -x "$$PY" ] || PY=/usr/bin/python3\nexec "$$PY" "%s/tools/vpms_noise.py" "$$@"\n' "$(abspath $(BUILD))" "$(CURDIR)" > $@
	chmod +x $@
CHECK_RUN += test/host/noise.sh

# ---- vpms-bench --replay LOG --config FILE (a recording as if from real hardware)
# The configuration file reader (libinih) goes into libvpmscfg.a, linked first
# by every program of LCM_LINK (redefined here with it and -linih).
CFGLIB := $(BUILD)/libvpmscfg.a
$(CFGLIB): $(BUILD)/obj/tools/config/cfgfile.o
	@mkdir -p $(@D)
	rm -f $@ && $(AR) rcs $@ $^
$(BUILD)/obj/tools/config/cfgfile.o: $(CFGFILE_HDRS)
LCM_LINK = $(CFGLIB) $(LCMLIB) $(SIMLIB) $(LIB) $(LCM_PKG_LIBS) $(INIH_LIBS) -lm
$(BUILD)/vpms-bench $(BUILD)/vpms-sim $(BUILD)/vpms-log2csv: $(CFGLIB)
CHECK_RUN += test/host/replay.sh

# ---- summary.json: version, git commit, configuration echo (tools/sim/run.c) ---
# build/git-commit holds the commit (rewritten only when it changes, so run.o
# is rebuilt then and only then).
HOST_GIT_COMMIT := $(shell git -C $(CURDIR) rev-parse --short=12 HEAD 2>/dev/null || echo unknown)$(shell git -C $(CURDIR) diff --quiet HEAD -- 2>/dev/null || echo -dirty)
.PHONY: FORCE
$(BUILD)/git-commit: FORCE
	@mkdir -p $(@D)
	@[ "$$(cat $@ 2>/dev/null)" = "$(HOST_GIT_COMMIT)" ] || echo "$(HOST_GIT_COMMIT)" > $@
$(BUILD)/obj/tools/sim/run.o: $(BUILD)/git-commit
$(BUILD)/obj/tools/sim/run.o: HOST_CPPFLAGS += -DVPMS_GIT_COMMIT=\"$(HOST_GIT_COMMIT)\"
CHECK_RUN += test/host/dbc.sh

# ---- vpms-record: lossless LCM recorder (deep subscription queue) --------------
HOST_TOOLS += $(BUILD)/vpms-record
all: $(BUILD)/vpms-record
tests: $(BUILD)/vpms-record
$(BUILD)/vpms-record: tools/lcm/vpms-record.c $(LCMLIB) $(SIMLIB) $(LIB) $(HDRS)
	$(CC) $(HOST_WARN) $(CFLAGS) $(LCM_CPPFLAGS) $< -o $@ $(LDFLAGS) $(SIMLIB) $(LIB) $(LCM_PKG_LIBS) -lm
CHECK_RUN += test/host/record.sh
