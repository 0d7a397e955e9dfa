#!/usr/bin/env python3
"""Figures 2-5 of tools/plot_sim.py, read straight from an LCM log; without
the simulator's truth (a real recording), the outputs with their sigma, the
health counters and the spectrum of the dynamic displacement.

usage: build/venv/bin/python tools/plot_lcm.py LOG [--out DIR] [--csv DIR]
           [--prefix P] [--every N] [--est-every N] [--types DIR]

LOG is an lcm-logger recording of a bench run (vpms-bench's PREFIX OUTPUT and
HEALTH, vpms-sim --lcm's PREFIX TRUTH). The messages are decoded with the
Python types lcm-gen makes from port/lcm/types (make lcm-py: BUILD/lcm/py,
the default of --types) and turned into the rows vpms-log2csv writes, by the
same rules: outputs, truth and health matched by tick; errors every N-th tick
(default 10 = the filter rate), estimates every est-every-th (default 100);
numbers printed to 9 significant digits. The figures are drawn from those very
numbers by tools/plot_sim.py's functions, so they are the ones plot_sim.py
draws from vpms-log2csv's CSVs. --csv DIR also writes them as DIR/outputs.csv,
errors.csv, estimates.csv. Default --out: out/.

Always drawn (truth or not): outputs.png (displacement, velocity, acceleration
and dynamic displacement per axis with their 1-sigma bands), health.png (the
sensors' health counters, the filters' bias sigmas, the step status) and
psd.png (Welch power spectral density of the dynamic displacement, m^2/Hz, and
its RMS per axis). With truth, Figs. 2-5 (errors) as well. Exit 1 only when the
log holds no outputs.

Runs in the pinned venv that tools/venv.sh makes (lcm, numpy, matplotlib from
PyPI: tools/requirements-plot.txt); `make deps` or `make venv` creates it.
"""
import argparse
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# tools/lcm/ (C sources) would pass for a namespace package "lcm" when the real
# one is missing: import lcm with this directory off the path.
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != HERE]
try:
    import lcm
    lcm.EventLog
except (ImportError, AttributeError):
    sys.exit("plot_lcm: no LCM Python module: run with the venv's python "
             "(build/venv/bin/python, made by make deps / make venv)")

sys.dont_write_bytecode = True     # no tools/__pycache__ in the work tree
sys.path.insert(0, HERE)
import numpy as np  # noqa: E402
import plot_sim  # noqa: E402  (sets the Agg backend)

# The LCM port's default channel names: vlcm_channels_default() in
# port/lcm/lcm_port.c (prefix "VPMS_" + OUTPUT, HEALTH) and the streamer's
# truth channel in tools/lcm/lcm_stream.c (prefix + TRUTH).
DEFAULT_PREFIX = "VPMS_"
SUFFIX_OUTPUT, SUFFIX_HEALTH, SUFFIX_TRUTH = "OUTPUT", "HEALTH", "TRUTH"
MAX_TICK = 100000000            # as vpms-log2csv: larger ticks are dropped as bad
RAD2DEGPH = 180.0 / math.pi * 3600.0
XYZ = "xyz"

OUTPUTS_HEADER = (
    "t_s,tick,filter_updated,disp_x_m,disp_y_m,disp_z_m,vel_x_mps,vel_y_mps,vel_z_mps,"
    "acc_x_mps2,acc_y_mps2,acc_z_mps2,dyn_disp_x_m,dyn_disp_y_m,dyn_disp_z_m,"
    "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,vel_sigma_x_mps,vel_sigma_y_mps,"
    "vel_sigma_z_mps,acc_sigma_x_mps2,acc_sigma_y_mps2,acc_sigma_z_mps2")
ERRORS_HEADER = (
    "t_s,disp_err_x_m,disp_err_y_m,disp_err_z_m,"
    "dyn_disp_err_x_m,dyn_disp_err_y_m,dyn_disp_err_z_m,"
    "vel_err_x_mps,vel_err_y_mps,vel_err_z_mps,"
    "acc_err_x_mps2,acc_err_y_mps2,acc_err_z_mps2,"
    "disp_sigma_x_m,disp_sigma_y_m,disp_sigma_z_m,"
    "vel_sigma_x_mps,vel_sigma_y_mps,vel_sigma_z_mps,"
    "acc_sigma_x_mps2,acc_sigma_y_mps2,acc_sigma_z_mps2,"
    "disp_true_x_m,disp_true_y_m,disp_true_z_m,nees,"
    "vel_rel_err_x_mps,vel_rel_err_y_mps,vel_rel_err_z_mps,"
    "acc_rel_err_x_mps2,acc_rel_err_y_mps2,acc_rel_err_z_mps2,"
    "vel_rel_true_x_mps,vel_rel_true_y_mps,vel_rel_true_z_mps")
ESTIMATES_HEADER = "t_s" + "".join(
    "".join(",imu%d_%s_%s_%s_%s" % (i, q, w, c, u) for w in ("est", "true", "sigma") for c in XYZ)
    for i in (1, 2) for q, u in (("gyro", "degph"), ("acc", "mps2")))


def load_types(types_dir):
    """Imports the lcm-gen Python package vpms from types_dir."""
    if not os.path.isfile(os.path.join(types_dir, "vpms", "__init__.py")):
        sys.exit("plot_lcm: no generated types in %s (make lcm-py, or --types DIR)" % types_dir)
    sys.path.insert(0, os.path.abspath(types_dir))
    import vpms
    return vpms


def g(x):
    """A number as vpms-log2csv prints it (%.9g)."""
    return "%.9g" % x


def v3(v, scale=1.0):
    return [g(v[0] * scale), g(v[1] * scale), g(v[2] * scale)]


def nees6(e, p):
    """e^T P^-1 e for a 6x6 SPD P by Cholesky, in vpms-log2csv's order of
    operations (same doubles); None when P is not positive definite."""
    ll = [[0.0] * 6 for _ in range(6)]
    for i in range(6):
        for j in range(i + 1):
            s = p[i][j]
            for k in range(j):
                s -= ll[i][k] * ll[j][k]
            if i == j:
                if not (s > 0.0) or not math.isfinite(s):
                    return None
                ll[i][i] = math.sqrt(s)
            else:
                ll[i][j] = s / ll[j][j]
    y = [0.0] * 6
    q = 0.0
    for i in range(6):
        s = e[i]
        for k in range(i):
            s -= ll[i][k] * y[k]
        y[i] = s / ll[i][i]
        q += y[i] * y[i]
    return q


def read_log(path, vpms, prefix):
    """Decodes OUTPUT, HEALTH, TRUTH of the log into {tick: [out, truth, filters]}
    (a later message for the same tick replaces an earlier one) and counts."""
    ch_out, ch_health, ch_truth = (prefix + s for s in (SUFFIX_OUTPUT, SUFFIX_HEALTH, SUFFIX_TRUTH))
    kinds = {ch_out: (0, vpms.output_msg_t, "tick"),
             ch_truth: (1, vpms.truth_msg_t, "seq"),       # truth seq == tick
             ch_health: (2, vpms.health_msg_t, "tick")}
    rows = {}
    n = [0, 0, 0]
    n_bad = 0
    try:
        log = lcm.EventLog(path, "r")
    except (IOError, OSError, ValueError) as e:
        sys.exit("plot_lcm: cannot read %s: %s" % (path, e))
    for ev in log:
        kind = kinds.get(ev.channel)
        if kind is None:
            continue
        slot, cls, key = kind
        try:
            m = cls.decode(ev.data)
        except (ValueError, struct.error):
            n_bad += 1
            continue
        tick = getattr(m, key)
        if tick < 0 or tick > MAX_TICK:
            n_bad += 1
            continue
        r = rows.setdefault(tick, [None, None, None, None])
        r[slot] = m.filter if slot == 2 else m
        if slot == 2:
            r[3] = m
        n[slot] += 1
    log.close()
    return rows, n, n_bad, (ch_out, ch_health, ch_truth)


def derive_rows(rows, every, est_every):
    """The rows of outputs.csv, errors.csv, estimates.csv (lists of strings),
    by vpms-log2csv's rules."""
    outs, errs, ests = [], [], []
    for tick in sorted(rows):
        o, tr, filt = rows[tick][:3]
        if o is None:
            continue
        t_s = o.t_us * 1e-6
        outs.append([g(t_s), "%d" % o.tick, "1" if o.filter_updated else "0"]
                    + v3(o.disp_body1_m) + v3(o.vel_body1_mps) + v3(o.acc_body1_mps2)
                    + v3(o.dyn_disp_body1_m) + v3(o.disp_sigma_m) + v3(o.vel_sigma_mps)
                    + v3(o.acc_sigma_mps2))
        if tr is None:
            continue
        if o.tick % every == 0:
            ed = [o.disp_body1_m[i] - tr.disp_body1_m[i] for i in range(3)]
            ey = [o.dyn_disp_body1_m[i] - tr.dyn_disp_body1_m[i] for i in range(3)]
            ev = [o.vel_body1_mps[i] - tr.vel_body1_mps[i] for i in range(3)]
            ea = [o.acc_body1_mps2[i] - tr.acc_body1_mps2[i] for i in range(3)]
            nees = nees6(ed + ev, o.dispvel_cov)
            evr = [o.vel_rel_body1_mps[i] - tr.vel_rel_body1_mps[i] for i in range(3)]
            ear = [o.acc_rel_body1_mps2[i] - tr.acc_rel_body1_mps2[i] for i in range(3)]
            errs.append([g(t_s)] + v3(ed) + v3(ey) + v3(ev) + v3(ea)
                        + v3(o.disp_sigma_m) + v3(o.vel_sigma_mps) + v3(o.acc_sigma_mps2)
                        + v3(tr.disp_body1_m) + [g(-1.0 if nees is None else nees)]
                        + v3(evr) + v3(ear) + v3(tr.vel_rel_body1_mps))
        if o.tick % est_every == 0 and filt is not None:
            row = [g(t_s)]
            for i in range(2):
                f = filt[i]
                row += (v3(f.gyro_sys_rad_s, RAD2DEGPH) + v3(tr.gyro_sys_rad_s[i], RAD2DEGPH)
                        + v3(f.gyro_sys_sigma, RAD2DEGPH) + v3(f.acc_sys_mps2)
                        + v3(tr.acc_sys_mps2[i]) + v3(f.acc_sys_sigma))
            ests.append(row)
    return outs, errs, ests


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(r) + "\n")


def columns(header, rows):
    """Column name -> numpy array of the printed numbers (what plot_sim.load
    would read back from the CSV)."""
    names = header.split(",")
    cols = list(zip(*rows)) if rows else [()] * len(names)
    return {nm: np.array([float(x) for x in c]) for nm, c in zip(names, cols)}


SENSORS = ("IMU1", "IMU2", "DS", "NS")
COUNTERS = ("rejected_nonfinite", "rejected_range", "rejected_time", "rejected_late",
            "rejected_gate", "rejected_full", "missing", "port_decode_errors", "port_seq_gaps",
            "port_overflow", "port_timeouts")


def outputs_figure(c, out):
    """Outputs with their 1-sigma bands (no truth needed)."""
    import matplotlib.pyplot as plt
    step = max(1, len(c["t_s"]) // 20000)  # drawn: at most ~20000 points per curve
    c = {k: v[::step] for k, v in c.items()}
    t = c["t_s"]
    fig, axs = plt.subplots(4, 3, figsize=(14, 11), sharex=True)
    rows = (("disp", "m", "disp_sigma"), ("vel", "mps", "vel_sigma"), ("acc", "mps2", "acc_sigma"),
            ("dyn_disp", "m", None))
    for r, (q, u, sq) in enumerate(rows):
        for k, a in enumerate(XYZ):
            ax = axs[r][k]
            y = c["%s_%s_%s" % (q, a, u)]
            ax.plot(t, y, lw=0.6)
            if sq is not None:
                sg = c["%s_%s_%s" % (sq, a, u)]
                ax.fill_between(t, y - sg, y + sg, alpha=0.3, lw=0, label="1 sigma")
            ax.set_title("%s %s (%s)" % (q, a, u.replace("mps2", "m/s^2").replace("mps", "m/s")),
                         fontsize=9)
            ax.grid(True, alpha=0.3)
    for ax in axs[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle("outputs (eq. 8.2, IMU1 axes) with 1-sigma bands")
    fig.tight_layout()
    path = os.path.join(out, "outputs.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def health_figure(rows, out):
    import matplotlib.pyplot as plt
    hs = [rows[k][3] for k in sorted(rows) if rows[k][3] is not None]
    if not hs:
        return None
    hs = hs[::max(1, len(hs) // 5000)]  # drawn: at most ~5000 points per curve
    t = np.array([h.t_us * 1e-6 for h in hs])
    fig, axs = plt.subplots(3, 2, figsize=(13, 10))
    for i, name in enumerate(SENSORS):
        ax = axs[i // 2][i % 2]
        for cn in COUNTERS:
            y = np.array([getattr(h.sensor[i], cn) for h in hs], dtype=float)
            if y.any():
                ax.plot(t, y, label=cn)
        ax.plot(t, [h.sensor[i].accepted for h in hs], "k--", lw=0.8, label="accepted")
        ax.set_yscale("symlog")
        ax.set_title("%s health counters (cumulative)" % name, fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    ax = axs[2][0]
    for i in range(2):
        for k, a in enumerate(XYZ):
            ax.semilogy(t, [h.filter[i].gyro_sys_sigma[k] * RAD2DEGPH for h in hs],
                        label="IMU%d gyro %s" % (i + 1, a))
    ax.set_title("gyro bias 1-sigma (deg/h)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ax = axs[2][1]
    for i in range(2):
        for k, a in enumerate(XYZ):
            ax.semilogy(t, [h.filter[i].acc_sys_sigma[k] for h in hs], label="IMU%d acc %s" % (i + 1, a))
    st = np.array([h.step_status for h in hs])
    ax.set_title("accelerometer bias 1-sigma (m/s^2); step status != 0 on %d of %d ticks"
                 % (int(np.sum(st != 0)), len(st)), fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out, "health.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def psd_figure(c, out, skip_s):
    """Welch PSD of the dynamic displacement (the high-pass output)."""
    import matplotlib.pyplot as plt
    from scipy.signal import welch
    t = c["t_s"]
    sel = t >= t[0] + skip_s
    if np.sum(sel) < 64:
        sel = np.ones_like(t, dtype=bool)
    dt = np.median(np.diff(t[sel]))
    fs = 1.0 / dt
    fig, ax = plt.subplots(figsize=(9, 5.5))
    summary = []
    for a in XYZ:
        y = c["dyn_disp_%s_m" % a][sel]
        nper = int(min(len(y), max(256, 2 ** int(np.log2(max(len(y) // 8, 1))))))
        f, p = welch(y - np.mean(y), fs=fs, nperseg=nper)
        ax.loglog(f[1:], p[1:], lw=0.8, label="%s: RMS %.3g m, peak %.3g Hz" % (
            a, float(np.std(y)), float(f[1:][np.argmax(p[1:])])))
        summary.append((a, float(f[1:][np.argmax(p[1:])])))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of dynamic displacement (m$^2$/Hz)")
    ax.set_title("dynamic displacement, Welch PSD (%.0f Hz outputs, first %.0f s left out)" % (fs, skip_s))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "psd.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path, summary


def main(argv):
    ap = argparse.ArgumentParser(prog="plot_lcm.py", description=__doc__.split("\n")[0])
    ap.add_argument("log", help="LCM log (lcm-logger)")
    ap.add_argument("--out", default="out", help="directory for the figures (default out/)")
    ap.add_argument("--csv", metavar="DIR", help="also write outputs/errors/estimates.csv there")
    ap.add_argument("--prefix", default=DEFAULT_PREFIX, help="channel prefix (default VPMS_)")
    ap.add_argument("--every", type=int, default=10, help="errors.csv every N ticks (default 10)")
    ap.add_argument("--est-every", type=int, default=100,
                    help="estimates.csv every N ticks (default 100)")
    ap.add_argument("--types", default=os.path.join(ROOT, "build", "lcm", "py"),
                    help="lcm-gen -p output holding package vpms (default build/lcm/py)")
    ap.add_argument("--psd-skip-s", type=float, default=10.0,
                    help="leave out the first S seconds (high-pass settling) from the PSD (default 10)")
    ap.add_argument("--version", action="version", version="plot_lcm.py (vpms) 0.2.0")
    a = ap.parse_args(argv[1:])
    if a.every < 1 or a.est_every < 1:
        ap.error("--every and --est-every must be >= 1")
    vpms = load_types(a.types)
    rows, n, n_bad, chans = read_log(a.log, vpms, a.prefix)
    outs, errs, ests = derive_rows(rows, a.every, a.est_every)
    print("plot_lcm: %d outputs, %d health, %d truth messages (%d undecodable) on %s; "
          "%d errors rows, %d estimates rows"
          % (n[0], n[2], n[1], n_bad, "/".join(chans), len(errs), len(ests)))
    if a.csv:
        os.makedirs(a.csv, exist_ok=True)
        write_csv(os.path.join(a.csv, "outputs.csv"), OUTPUTS_HEADER, outs)
        if n[1] > 0:
            write_csv(os.path.join(a.csv, "errors.csv"), ERRORS_HEADER, errs)
            write_csv(os.path.join(a.csv, "estimates.csv"), ESTIMATES_HEADER, ests)
        print("plot_lcm: wrote CSVs in %s" % a.csv)
    if not outs:
        sys.exit("plot_lcm: no outputs in %s: the figures need outputs (%s)" % (a.log, chans[0]))
    os.makedirs(a.out, exist_ok=True)
    oc = columns(OUTPUTS_HEADER, outs)
    print("plot_lcm: wrote %s" % outputs_figure(oc, a.out))
    hp = health_figure(rows, a.out)
    if hp:
        print("plot_lcm: wrote %s" % hp)
    pp, peaks = psd_figure(oc, a.out, a.psd_skip_s)
    print("plot_lcm: wrote %s (PSD peaks: %s)" % (pp, ", ".join("%s %.3g Hz" % x for x in peaks)))
    if not errs or not ests:
        print("plot_lcm: no simulator truth (%s) for the outputs: no error figures (Figs. 2-5)"
              % chans[2])
        return 0
    for p in plot_sim.plot_figures(columns(ERRORS_HEADER, errs),
                                   columns(ESTIMATES_HEADER, ests), a.out):
        print("plot_lcm: wrote %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
