#!/usr/bin/env python3
"""Flat M7 profile of the example firmware: instructions per tick by source
file (stage) and by function.

  profile.py vpms-fw.map profile.txt TICKS [TOP]

profile.txt: "VADDR N_INSNS EXECUTIONS" per translated block
(tools/target/insn_plugin.c profile=FILE). Each block is attributed to the
input section of the linker map that holds its first instruction (the core
is built with -ffunction-sections: one section per function; in a plain
.text section, to the map's symbol at or below it). The whole run
is counted (vpms_init and the digest harness too: the harness rows are
fw_app.o and main.o), divided by TICKS.
"""
import bisect
import re
import sys

SEC = re.compile(r"^ (\.text\S*)\s*(?:(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S+))?\s*$")
CONT = re.compile(r"^\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S+)\s*$")
SYM = re.compile(r"^\s+(0x[0-9a-f]+)\s+([A-Za-z_][A-Za-z0-9_.$]*)\s*$")


def unit(obj):
    m = re.search(r"\(([^)]+)\)$", obj)      # lib.a(member.o)
    name = m.group(1) if m else obj.rsplit("/", 1)[-1]
    if "libm.a" in obj or "libc.a" in obj or "libgcc.a" in obj:
        return "newlib/libgcc"
    return name


def load_map(path):
    secs, syms = [], []
    on = False
    pending = None
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("Linker script and memory map"):
                on = True
                continue
            if not on:
                continue
            y = SYM.match(line)
            if y:
                syms.append((int(y.group(1), 16), y.group(2)))
                continue
            m = SEC.match(line)
            if m:
                if m.group(2):
                    pending = None
                    add(secs, m.group(1), m.group(2), m.group(3), m.group(4))
                else:
                    pending = m.group(1)
                continue
            if pending:
                c = CONT.match(line)
                if c:
                    add(secs, pending, c.group(1), c.group(2), c.group(3))
                pending = None
    secs.sort()
    syms.sort()
    return secs, syms


def add(secs, name, addr, size, obj):
    a, n = int(addr, 16), int(size, 16)
    if n > 0:
        func = name[len(".text."):] if name.startswith(".text.") else "(" + unit(obj) + ")"
        secs.append((a, a + n, func, unit(obj)))


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    secs, syms = load_map(sys.argv[1])
    starts = [s[0] for s in secs]
    sym_at = [a for a, _ in syms]
    ticks = float(sys.argv[3])
    top = int(sys.argv[4]) if len(sys.argv) > 4 else 25
    by_func, by_unit, total = {}, {}, 0
    with open(sys.argv[2]) as f:
        for line in f:
            va, n, ex = line.split()
            insns = int(n) * int(ex)
            total += insns
            i = bisect.bisect_right(starts, int(va, 16)) - 1
            if i >= 0 and secs[i][0] <= int(va, 16) < secs[i][1]:
                func, u = secs[i][2], secs[i][3]
                if func.startswith("("):          # a plain .text: the symbol below
                    j = bisect.bisect_right(sym_at, int(va, 16)) - 1
                    if j >= 0 and syms[j][0] >= secs[i][0]:
                        func = syms[j][1]
            else:
                func, u = "(unmapped)", "(unmapped)"
            by_func[(u, func)] = by_func.get((u, func), 0) + insns
            by_unit[u] = by_unit.get(u, 0) + insns
    print(f"profile: {total / ticks:,.0f} instructions per tick over {ticks:.0f} ticks "
          "(whole run, harness included)")
    print(f"{'file (stage)':<24} {'instr/tick':>12} {'share':>7}")
    for u, v in sorted(by_unit.items(), key=lambda kv: -kv[1]):
        print(f"{u:<24} {v / ticks:12,.0f} {100.0 * v / total:6.1f}%")
    print(f"\n{'function':<36} {'file':<18} {'instr/tick':>12} {'share':>7}")
    for (u, fn), v in sorted(by_func.items(), key=lambda kv: -kv[1])[:top]:
        print(f"{fn:<36} {u:<18} {v / ticks:12,.0f} {100.0 * v / total:6.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
