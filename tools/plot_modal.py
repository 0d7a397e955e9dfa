#!/usr/bin/python3
"""Modal tracker time series (issue 14): frequency and damping of each mode
against time, with the +-1 sigma band and the truth.

usage: plot_modal.py DIR   (written by `make modal-plot`: build/vpms-modal-mc 20 DIR)
       plot_modal.py FILE/modes.csv  (vpms-sim's or vpms-log2csv's: the tracker
                                      attached to the system) -> FILE/../modes.png

Reads DIR/flutter.csv and DIR/three.csv (columns: tools/sim/modal_run.h) and
writes DIR/modal_flutter.png and DIR/modal_three.png. A modes.csv (columns:
tools/sim/run.h) lists the valid modes sorted by frequency at each solve; its
rows are joined into tracks by frequency (within 10 % of a track's last one). In the damping panels
the warning threshold (1 %, tools/sim/modal_run.c) is dashed and the times
with a warning flag are marked.
Needs numpy and matplotlib (Debian: python3-numpy, python3-matplotlib).
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

WARN_FLAGS = 0x04 | 0x08
THRESHOLD = 0.01


def plot(path_csv, path_png, title, threshold):
    d = np.genfromtxt(path_csv, delimiter=",", names=True)
    modes = np.unique(d["mode"]).astype(int)
    fig, ax = plt.subplots(2, len(modes), figsize=(4.5 * len(modes), 6.5), squeeze=False)
    for c, m in enumerate(modes):
        r = d[d["mode"] == m]
        t = r["t_s"]
        for row, (key, sig, true, scale, unit) in enumerate((
                ("freq_hz", "freq_sigma_hz", "freq_true_hz", 1.0, "Hz"),
                ("damping", "damping_sigma", "damping_true", 100.0, "%"))):
            a = ax[row][c]
            v, s = r[key] * scale, r[sig] * scale
            a.fill_between(t, v - s, v + s, color="tab:blue", alpha=0.25, label="estimate +- 1 sigma")
            a.plot(t, v, color="tab:blue", lw=1.0, label="estimate")
            a.plot(t, r[true] * scale, color="k", lw=1.2, label="truth")
            if row == 1:
                if threshold is not None:
                    a.axhline(threshold * 100.0, color="tab:red", ls="--", lw=1.0, label="threshold")
                w = (r["flags"].astype(int) & WARN_FLAGS) != 0
                if w.any():
                    a.plot(t[w], v[w], "v", color="tab:red", ms=3, label="warning")
            a.set_xlabel("t (s)")
            a.set_ylabel(("frequency" if row == 0 else "damping") + " (" + unit + ")")
            a.grid(True, alpha=0.3)
            if row == 0:
                a.set_title("mode %d (%.2f Hz)" % (m, r["freq_true_hz"][0]))
            if c == 0:
                a.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path_png, dpi=110)
    plt.close(fig)


def tracks_of(d):
    """Row indices per track: each row joins the track with the nearest last
    frequency within 10 %, one row per track per solve."""
    tracks = []
    for t in np.unique(d["t_s"]):
        taken = set()
        for i in np.nonzero(d["t_s"] == t)[0]:
            f = d["freq_hz"][i]
            best, bd = None, 0.1
            for k, tr in enumerate(tracks):
                if k in taken:
                    continue
                rel = abs(f - d["freq_hz"][tr[-1]]) / d["freq_hz"][tr[-1]]
                if rel < bd:
                    best, bd = k, rel
            if best is None:
                tracks.append([i])
                best = len(tracks) - 1
            else:
                tracks[best].append(i)
            taken.add(best)
    return [np.array(tr) for tr in tracks if len(tr) >= 3]


def plot_modes(path_csv, path_png):
    d = np.genfromtxt(path_csv, delimiter=",", names=True)
    d = np.atleast_1d(d)
    tracks = tracks_of(d)
    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for k, tr in enumerate(tracks):
        r = d[tr]
        c = "C%d" % (k % 10)
        for row, (key, sig, true, scale) in enumerate((
                ("freq_hz", "freq_sigma_hz", "freq_true_hz", 1.0),
                ("damping", "damping_sigma", "damping_true", 100.0))):
            a = ax[row]
            v, s = r[key] * scale, r[sig] * scale
            a.fill_between(r["t_s"], v - s, v + s, color=c, alpha=0.2)
            a.plot(r["t_s"], v, color=c, lw=1.0,
                   label="%.2f Hz" % r["freq_hz"][-1] if row == 0 else None)
            if np.isfinite(r[true]).any():
                a.plot(r["t_s"], r[true] * scale, color=c, lw=1.0, ls="--")
            if row == 1:
                w = (r["flags"].astype(int) & WARN_FLAGS) != 0
                if w.any():
                    a.plot(r["t_s"][w], v[w], "v", color="tab:red", ms=3)
    ax[0].set_ylabel("frequency (Hz)")
    ax[1].set_ylabel("damping (%)")
    ax[1].set_xlabel("t (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=7, loc="best", title="estimate +- 1 sigma (dashed: truth)")
    fig.suptitle("modal tracker attached to vpms (%s)" % os.path.basename(os.path.dirname(
        os.path.abspath(path_csv))))
    fig.tight_layout()
    fig.savefig(path_png, dpi=110)
    plt.close(fig)


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else "build/modal"
    if d.endswith(".csv"):
        png = os.path.join(os.path.dirname(os.path.abspath(d)), "modes.png")
        plot_modes(d, png)
        print("plot_modal: %s" % png)
        return
    plot(os.path.join(d, "flutter.csv"), os.path.join(d, "modal_flutter.png"),
         "flutter onset: 8 Hz mode 3 % -> 0.3 % over 120 s (memory 30 s)", THRESHOLD)
    plot(os.path.join(d, "three.csv"), os.path.join(d, "modal_three.png"),
         "three modes, turbulence only (no forgetting)", None)
    print("plot_modal: %s/modal_flutter.png, %s/modal_three.png" % (d, d))


if __name__ == "__main__":
    main()
