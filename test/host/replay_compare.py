#!/usr/bin/env python3
"""RMS output errors of replay CSVs (vpms-bench --csv) against the truth in
the recording (vpms-sim --lcm, TRUTH channel), over the last WINDOW seconds.

    replay_compare.py REC.lcm TYPES_DIR WINDOW_S REF.csv TEST.csv [MAX_RATIO]

Prints a table; with MAX_RATIO exits 1 unless every RMS error of TEST is at
most MAX_RATIO times REF's (per quantity and axis; a floor of 1e-6 in the
quantity's unit keeps tiny reference errors from failing the ratio)."""
import sys

import numpy as np


def truth(path, types):
    sys.path.insert(0, types)
    import lcm
    from vpms import truth_msg_t
    rows = {}
    for ev in lcm.EventLog(path, "r"):
        if ev.channel.endswith("TRUTH"):
            m = truth_msg_t.decode(ev.data)
            rows[m.seq] = (m.disp_body1_m, m.vel_body1_mps, m.acc_body1_mps2, m.dyn_disp_body1_m)
    return rows


def rms(csv, tr, window):
    d = np.genfromtxt(csv, delimiter=",", names=True)
    t = d["t_s"]
    sel = t >= t[-1] - window
    ticks = d["tick"][sel].astype(int)
    out = {}
    for q, (cols, k) in {"disp_m": ("disp", 0), "vel_mps": ("vel", 1), "acc_mps2": ("acc", 2),
                         "dyn_disp_m": ("dyn_disp", 3)}.items():
        unit = q.split("_")[-1]
        est = np.column_stack([d["%s_%s_%s" % (cols, a, unit)][sel] for a in "xyz"])
        ref = np.array([tr[int(i)][k] for i in ticks])
        out[q] = np.sqrt(np.mean((est - ref) ** 2, axis=0))
    return out


def main(a):
    tr = truth(a[0], a[1])
    window = float(a[2])
    r0, r1 = rms(a[3], tr, window), rms(a[4], tr, window)
    limit = float(a[5]) if len(a) > 5 else None
    bad = 0
    print("%-11s %-36s %-36s %s" % ("RMS error", "reference (simulator config+alignment)",
                                    "replay (config file, aligned from data)", "ratio"))
    for q in r0:
        ratio = r1[q] / np.maximum(r0[q], 1e-6)
        flag = limit is not None and np.any(ratio > limit)
        bad += flag
        print("%-11s %-36s %-36s %s%s" % (q, " ".join("%.3e" % x for x in r0[q]),
                                          " ".join("%.3e" % x for x in r1[q]),
                                          " ".join("%.2f" % x for x in ratio), "  > %g" % limit if flag else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
