#!/usr/bin/env python3
"""Flat M7 profile of the example firmware: instructions per tick by source
file (stage) and by function.

  profile.py vpms-fw.map profile.txt plugin-summary.txt [TOP]

profile.txt: "VADDR N_INSNS EXECUTIONS IN_TICKS IN_EPOCH_TICKS" per
translated block (tools/target/insn_plugin.c profile=FILE); the summary
(out=FILE) gives the tick and epoch counts. Each block is attributed to the
input section of the linker map that holds its first instruction (the core
is built with -ffunction-sections: one section per function; in a plain
.text section, to the map's symbol at or below it). Only executions inside
the ticks count (vpms_run_tick); columns: per plain tick, per epoch tick,
mean per tick, share.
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
    summary = {}
    with open(sys.argv[3]) as f:
        for line in f:
            k, v = line.split()
            summary[k] = float(v)
    ticks, epochs = summary["ticks"], summary["epochs"]
    plain = ticks - epochs
    top = int(sys.argv[4]) if len(sys.argv) > 4 else 25
    by_func, by_unit = {}, {}
    tot = [0, 0, 0]     # inside ticks: plain, epoch; outside ticks
    with open(sys.argv[2]) as f:
        for line in f:
            va, n, ex, tk, ep = (int(x, 0) for x in line.split())
            row = (n * (tk - ep), n * ep, n * (ex - tk))
            i = bisect.bisect_right(starts, va) - 1
            if i >= 0 and secs[i][0] <= va < secs[i][1]:
                func, u = secs[i][2], secs[i][3]
                if func.startswith("("):          # a plain .text: the symbol below
                    j = bisect.bisect_right(sym_at, va) - 1
                    if j >= 0 and syms[j][0] >= secs[i][0]:
                        func = syms[j][1]
            else:
                func, u = "(unmapped)", "(unmapped)"
            for key, table in (((u, func), by_func), (u, by_unit)):
                acc = table.setdefault(key, [0, 0, 0])
                for c in range(3):
                    acc[c] += row[c]
            for c in range(3):
                tot[c] += row[c]

    def cols(v):
        return (f"{v[0] / plain if plain else 0:12,.0f} {v[1] / epochs if epochs else 0:12,.0f} "
                f"{(v[0] + v[1]) / ticks:12,.0f} {100.0 * (v[0] + v[1]) / (tot[0] + tot[1]):6.1f}%")

    head = f"{'plain tick':>12} {'epoch tick':>12} {'mean tick':>12} {'share':>7}"
    print(f"profile: M7 instructions inside the 1 kHz ticks ({ticks:.0f} ticks, {epochs:.0f} "
          f"with a filter epoch); outside them (init, digest): {tot[2]:,.0f} in all")
    print(f"{'file (stage)':<22} {head}")
    for u, v in sorted(by_unit.items(), key=lambda kv: -(kv[1][0] + kv[1][1])):
        if v[0] + v[1] > 0:
            print(f"{u:<22} {cols(v)}")
    print(f"{'total':<22} {cols(tot)}")
    print(f"\n{'function':<30} {'file':<16} {head}")
    for (u, fn), v in sorted(by_func.items(), key=lambda kv: -(kv[1][0] + kv[1][1]))[:top]:
        print(f"{fn[:30]:<30} {u[:16]:<16} {cols(v)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
