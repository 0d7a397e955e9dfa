#!/usr/bin/env python3
"""vpms-noise: IMU noise figures from a static recording (Allan deviation).

    vpms-noise REC [--out DIR] [--json OUT] [--imu 0|1] [--channel CH] [--skip-s S]

REC is a CSV with the header t_s,gx,gy,gz,ax,ay,az (s, rad/s, m/s^2), or an
LCM log (lcm-logger) holding imu_msg_t messages on CH (default VPMS_IMU1).
Per axis: the overlapping Allan deviation (allantools.oadev) of the rate and
of the specific force, then a weighted non-negative least-squares fit of the
IEEE 952 model

    AVAR(tau) = N^2 / tau  +  (2 ln 2 / pi) B^2  +  K^2 tau / 3

where N is the white-noise density (angle / velocity random walk: the -1/2
slope line read at tau = 1 s), B the bias instability (the flat floor is
0.664 B) and K the rate random walk (the +1/2 slope line read at tau = 3 s).
The bias instability is also given as the first-order Markov process that
vpms_config_t models: its correlation time T = tau_floor / 1.89 (the Allan
deviation of a Markov process peaks at 1.89 T) and its sigma chosen so that
that peak equals the floor 0.664 B.

Writes DIR/allan.png (measured deviations and fitted lines), DIR/noise.ini (a
configuration snippet for the [imuN] section, vpms-config format: axis means,
since the filter takes one figure per triad) and, with --json, the figures
per axis in SI units. Exit 0; 1 on a failure (unreadable or wrong file, too
short a recording); 2 on bad usage.
"""
import json
import math
import os
import struct
import sys

VERSION = "0.2.0"  # include/vpms/version.h (test/host/cli.sh checks they agree)
PROG = "vpms-noise"

OPTIONS = [
    ("--out", "DIR", "directory; default noise-out", "where allan.png and noise.ini go"),
    ("--json", "OUT", "path", "the figures per axis (SI) as JSON"),
    ("--imu", "N", "0|1; default 0", "config section of the snippet: imu0 (IMU1) or imu1 (IMU2)"),
    ("--channel", "CH", "LCM channel; default VPMS_IMU1", "the IMU's channel in an LCM log"),
    ("--skip-s", "S", "s, >= 0; default 0", "drop the first S seconds (warm-up)"),
]
SYNOPSIS = "REC [options]"
PURPOSE = ("IMU noise identification from a static recording (CSV t_s,gx,gy,gz,ax,ay,az in\n"
           "s, rad/s, m/s^2, or an LCM log of imu_msg_t): Allan deviation, white noise, bias\n"
           "instability, rate random walk and a first-order Markov equivalent per axis.")

FLOOR = math.sqrt(2.0 * math.log(2.0) / math.pi)  # 0.664: flat Allan deviation / B
CSV_COLUMNS = ["t_s", "gx", "gy", "gz", "ax", "ay", "az"]


class Failure(Exception):
    pass


def usage_text():
    lines = ["usage: %s %s" % (PROG, SYNOPSIS), PURPOSE, "options:"]
    rows = OPTIONS + [("--help", None, None, "this text, then exit 0"),
                      ("--version", None, None, "print the vpms version, then exit 0")]
    for name, arg, rng, hlp in rows:
        head = name + (" " + arg if arg else "")
        lines.append("  %-22s %s%s" % (head, hlp, " [%s]" % rng if rng else ""))
    lines.append("exit status: 0 success, 1 failure, 2 usage error")
    return "\n".join(lines)


def parse_args(argv):
    if "--help" in argv or "-h" in argv:
        print(usage_text())
        sys.exit(0)
    if "--version" in argv:
        print("%s (vpms) %s" % (PROG, VERSION))
        sys.exit(0)
    takes = {o[0]: o for o in OPTIONS}
    opts = {"--out": "noise-out", "--json": None, "--imu": "0", "--channel": "VPMS_IMU1",
            "--skip-s": "0"}
    pos = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("-") and a != "-":
            if a not in takes:
                usage_error("unknown option '%s' (try --help)" % a)
            if i + 1 >= len(argv):
                usage_error("%s needs a value (%s)" % (a, takes[a][2]))
            opts[a] = argv[i + 1]
            i += 2
            continue
        pos.append(a)
        i += 1
    if len(pos) != 1:
        usage_error("one recording REC expected (try --help)")
    if opts["--imu"] not in ("0", "1"):
        usage_error("--imu: bad value '%s' (0|1)" % opts["--imu"])
    try:
        skip = float(opts["--skip-s"])
        if not (skip >= 0.0 and math.isfinite(skip)):
            raise ValueError
    except ValueError:
        usage_error("--skip-s: bad value '%s' (s, >= 0)" % opts["--skip-s"])
    opts["--skip-s"] = skip
    return pos[0], opts


def usage_error(msg):
    print("%s: %s" % (PROG, msg), file=sys.stderr)
    sys.exit(2)


# ---- input -------------------------------------------------------------------

LCM_SYNC = b"\xed\xa1\xda\x01"


def read_recording(path, channel):
    import numpy as np
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except OSError as e:
        raise Failure("cannot read %s: %s" % (path, e.strerror))
    if head == LCM_SYNC:
        return read_lcm(path, channel)
    with open(path, "r", errors="replace") as f:
        first = f.readline().strip()
    cols = [c.strip() for c in first.split(",")]
    if cols != CSV_COLUMNS:
        raise Failure("%s: neither an LCM log nor a CSV with the header %s (first line: '%s')"
                      % (path, ",".join(CSV_COLUMNS), first[:60]))
    try:
        d = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise Failure("%s: bad CSV row: %s" % (path, e))
    if d.shape[1] != 7:
        raise Failure("%s: %d columns, expected 7" % (path, d.shape[1]))
    return d[:, 0], d[:, 1:4], d[:, 4:7]


def read_lcm(path, channel):
    import numpy as np
    import lcm
    # imu_msg_t (port/lcm/types/imu_msg_t.lcm): fingerprint, t_us, seq, sensor_id,
    # w_body_rad_s[3], f_body_mps2[3], status; big-endian
    fmt = ">8xqqb3d3di"
    size = struct.calcsize(fmt)
    t, w, f = [], [], []
    n_other = n_bad = n_status = 0
    for ev in lcm.EventLog(path, "r"):
        if ev.channel != channel:
            n_other += 1
            continue
        if len(ev.data) != size:
            n_bad += 1
            continue
        v = struct.unpack(fmt, ev.data)
        if v[9] != 0:
            n_status += 1
            continue
        t.append(v[0] * 1e-6)
        w.append(v[3:6])
        f.append(v[6:9])
    if not t:
        raise Failure("%s: no imu_msg_t on channel %s (%d other events, %d undecodable)"
                      % (path, channel, n_other, n_bad))
    if n_bad or n_status:
        print("%s: %s: %d undecodable and %d status-flagged messages left out"
              % (PROG, path, n_bad, n_status), file=sys.stderr)
    return np.array(t), np.array(w), np.array(f)


# ---- analysis ----------------------------------------------------------------

def markov_peak():
    """max over x = tau/T of AVAR_GM(tau) / sigma^2, and its x."""
    import numpy as np
    x = np.logspace(-1, 1.5, 20001)
    g = (2.0 / x) * (1.0 - (1.0 / (2.0 * x)) * (3.0 - 4.0 * np.exp(-x) + np.exp(-2.0 * x)))
    k = int(np.argmax(g))
    return float(x[k]), float(g[k])


def analyse_axis(y, fs):
    import allantools
    import numpy as np
    from scipy.optimize import nnls
    n = len(y)
    T = n / fs
    taus = np.unique(np.round(np.logspace(0, math.log10(n / 9.0), 60))) / fs
    taus_out, ad, _ade, ns = allantools.oadev(y - np.mean(y), rate=fs, data_type="freq",
                                              taus=taus)
    taus_out = np.asarray(taus_out)
    avar = np.asarray(ad) ** 2
    ok = (avar > 0) & (np.asarray(ns) > 1)
    tau, avar, ns = taus_out[ok], avar[ok], np.asarray(ns)[ok]
    # relative error of an AVAR estimate ~ 1/sqrt(independent averages) ~ sqrt(tau/T)
    w = np.sqrt(T / tau) / avar
    A = np.column_stack([1.0 / tau, np.full_like(tau, FLOOR ** 2), tau / 3.0])
    coef, _ = nnls(A * w[:, None], avar * w)
    N, B, K = (math.sqrt(max(c, 0.0)) for c in coef)
    # floor location: where the fitted deviation is smallest
    grid = np.logspace(math.log10(tau[0]), math.log10(tau[-1]), 400)
    model = np.sqrt(coef[0] / grid + coef[1] * FLOOR ** 2 + coef[2] * grid / 3.0)
    tau_floor = float(grid[int(np.argmin(model))])
    x_pk, g_pk = markov_peak()
    return {
        "tau": tau, "adev": np.sqrt(avar), "N": N, "B": B, "K": K, "tau_floor": tau_floor,
        "markov_tau": tau_floor / x_pk, "markov_sigma": FLOOR * B / math.sqrt(g_pk),
    }


def plot(path, res, fs, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, axs = plt.subplots(1, 2, figsize=(12, 5))
    for ax, kind, unit in ((axs[0], "gyro", "rad/s"), (axs[1], "acc", "m/s$^2$")):
        for k, name in enumerate("xyz"):
            r = res[kind][k]
            line, = ax.loglog(r["tau"], r["adev"], ".", ms=4, label="%s %s" % (kind, name))
            t = r["tau"]
            c = line.get_color()
            if r["N"] > 0:
                ax.loglog(t, r["N"] / np.sqrt(t), "--", color=c, lw=0.8)
            if r["B"] > 0:
                ax.loglog(t, np.full_like(t, FLOOR * r["B"]), ":", color=c, lw=0.8)
            if r["K"] > 0:
                ax.loglog(t, r["K"] * np.sqrt(t / 3.0), "-.", color=c, lw=0.8)
            ax.loglog(t, np.sqrt(r["N"] ** 2 / t + (FLOOR * r["B"]) ** 2 + r["K"] ** 2 * t / 3.0),
                      "-", color=c, lw=1.0)
        ax.set_xlabel("tau (s)")
        ax.set_ylabel("Allan deviation (%s)" % unit)
        ax.set_title("%s: fits N/sqrt(tau) --, 0.664 B :, K sqrt(tau/3) -., sum -" % kind)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def num(v):
    s = "%.15g" % v
    return s if float(s) == v else "%.17g" % v


def main(argv):
    rec, opts = parse_args(argv)
    try:
        import numpy as np
        import allantools  # noqa: F401  (fail early with a clear message)
        import scipy.optimize  # noqa: F401
    except ImportError as e:
        raise Failure("%s: the pinned venv is needed (make venv; tools/requirements-plot.txt)" % e)
    t, w, f = read_recording(rec, opts["--channel"])
    keep = t >= t[0] + opts["--skip-s"]
    t, w, f = t[keep], w[keep], f[keep]
    if len(t) < 1000:
        raise Failure("%s: %d samples: too short for an Allan deviation (need >= 1000)" % (rec, len(t)))
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise Failure("%s: time stamps not increasing" % rec)
    fs = 1.0 / float(np.median(dt))
    if float(np.max(dt)) > 1.5 / fs:
        print("%s: warning: %d gaps longer than 1.5 sample periods (Allan deviation assumes even "
              "sampling)" % (PROG, int(np.sum(dt > 1.5 / fs))), file=sys.stderr)
    T = len(t) / fs
    print("%s: %s: %d samples at %.6g Hz, %.1f s" % (PROG, rec, len(t), fs, T), file=sys.stderr)
    res = {"gyro": [], "acc": []}
    for kind, data in (("gyro", w), ("acc", f)):
        for k in range(3):
            res[kind].append(analyse_axis(data[:, k], fs))
            print("%s: %s %s done" % (PROG, kind, "xyz"[k]), file=sys.stderr)
    out = opts["--out"]
    os.makedirs(out, exist_ok=True)
    plot(os.path.join(out, "allan.png"), res, fs, "%s: %d samples, %.6g Hz, %.0f s"
         % (os.path.basename(rec), len(t), fs, T))

    def per_axis(kind, key):
        return [res[kind][k][key] for k in range(3)]

    figures = {
        "gyro_white_rad_s_sqrthz": per_axis("gyro", "N"),
        "acc_white_mps2_sqrthz": per_axis("acc", "N"),
        "gyro_bias_instability_rad_s": per_axis("gyro", "B"),
        "acc_bias_instability_mps2": per_axis("acc", "B"),
        "gyro_rrw_rad_s2_sqrthz": per_axis("gyro", "K"),
        "acc_rrw_mps3_sqrthz": per_axis("acc", "K"),
        "gyro_markov_sigma_rad_s": per_axis("gyro", "markov_sigma"),
        "gyro_markov_tau_s": per_axis("gyro", "markov_tau"),
        "acc_markov_sigma_mps2": per_axis("acc", "markov_sigma"),
        "acc_markov_tau_s": per_axis("acc", "markov_tau"),
    }
    mean = {k: float(np.mean(v)) for k, v in figures.items()}
    sec = "imu" + opts["--imu"]
    ini = os.path.join(out, "noise.ini")
    with open(ini, "w") as fo:
        fo.write("; vpms-noise %s: %s, %d samples at %.6g Hz (%.0f s); means over the three axes\n"
                 % (VERSION, os.path.basename(rec), len(t), fs, T))
        fo.write("; merge into a vpms configuration file (vpms-config --write-default, --check)\n")
        fo.write("[%s]\n" % sec)
        for key, fig in (("gyro_arw_rad_s_rthz", "gyro_white_rad_s_sqrthz"),
                         ("gyro_markov_sigma_rad_s", "gyro_markov_sigma_rad_s"),
                         ("gyro_markov_tau_s", "gyro_markov_tau_s"),
                         ("acc_vrw_mps2_rthz", "acc_white_mps2_sqrthz"),
                         ("acc_markov_sigma_mps2", "acc_markov_sigma_mps2"),
                         ("acc_markov_tau_s", "acc_markov_tau_s")):
            fo.write("%s = %s\n" % (key, num(mean[fig])))
        fo.write("; not modelled by vpms_config_t: rate random walk, gyro %s rad/s^2/sqrt(Hz), "
                 "acc %s m/s^3/sqrt(Hz);\n; bias instability (B) gyro %s rad/s, acc %s m/s^2\n"
                 % (num(mean["gyro_rrw_rad_s2_sqrthz"]), num(mean["acc_rrw_mps3_sqrthz"]),
                    num(mean["gyro_bias_instability_rad_s"]), num(mean["acc_bias_instability_mps2"])))
    if opts["--json"]:
        doc = {"version": VERSION, "recording": rec, "samples": int(len(t)), "rate_hz": fs,
               "duration_s": T}
        doc.update(figures)
        with open(opts["--json"], "w") as fo:
            json.dump(doc, fo, indent=1)
            fo.write("\n")
    for kind, u, uk in (("gyro", "rad/s/sqrt(Hz)", "rad/s"), ("acc", "m/s^2/sqrt(Hz)", "m/s^2")):
        for k in range(3):
            r = res[kind][k]
            print("%s %s: white %.4g %s, bias instability %.4g %s, RRW %.4g, Markov %.4g %s / %.4g s"
                  % (kind, "xyz"[k], r["N"], u, r["B"], uk, r["K"], r["markov_sigma"], uk,
                     r["markov_tau"]))
    print("%s: wrote %s, %s%s" % (PROG, os.path.join(out, "allan.png"), ini,
                                  ", " + opts["--json"] if opts["--json"] else ""), file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except Failure as e:
        print("%s: %s" % (PROG, e), file=sys.stderr)
        sys.exit(1)
