#!/usr/bin/python3
"""Plots of a vpms-sim run, like the paper's Figures 2-5.

usage: plot_sim.py [DIR]   (default out/)

Reads DIR/errors.csv and DIR/estimates.csv (written by build/vpms-sim, run 0)
and writes into DIR:
  fig2_displacement.png      total displacement error (eq. 8.2), IMU1 axes
  fig2b_dyn_displacement.png dynamic displacement error (0.1 Hz high-pass)
  fig3_velocity.png          velocity error
  fig4_acc_bias.png          IMU2 accelerometer systematic error: estimate,
                             truth, estimate +- 1 sigma
  fig5_gyro_bias.png         IMU2 gyro systematic error, same
Error plots show the error, the filter's +-1 sigma and the +-RMS envelope of
the error over a sliding 10 s window.
Needs numpy and matplotlib (Debian: python3-numpy, python3-matplotlib).
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

AXES = ("x (forward)", "y (up)", "z (right wing)")
RMS_WINDOW_S = 10.0


def load(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    if data.size == 0:
        raise SystemExit("plot_sim: %s has no rows" % path)
    return data


def sliding_rms(t, e, window_s):
    """RMS of e over the trailing window (causal), same length as e."""
    dt = np.median(np.diff(t)) if len(t) > 1 else 1.0
    n = max(1, int(round(window_s / dt)))
    c = np.concatenate(([0.0], np.cumsum(e * e)))
    idx = np.arange(1, len(e) + 1)
    lo = np.maximum(0, idx - n)
    return np.sqrt((c[idx] - c[lo]) / (idx - lo))


def error_figure(d, prefix, sigma_prefix, unit, title, out, ylim_from_s=20.0):
    t = d["t_s"]
    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for k, ax in enumerate(axs):
        c = "xyz"[k]
        e = d["%s_%s_%s" % (prefix, c, unit)]
        ax.plot(t, e, lw=0.5, color="tab:blue", label="error")
        if sigma_prefix is not None:
            s = d["%s_%s_%s" % (sigma_prefix, c, unit)]
            ax.plot(t, s, lw=1.0, color="tab:red", label="filter $\\pm1\\sigma$")
            ax.plot(t, -s, lw=1.0, color="tab:red")
        r = sliding_rms(t, e, RMS_WINDOW_S)
        ax.plot(t, r, lw=1.2, color="black", ls="--", label="$\\pm$RMS (10 s)")
        ax.plot(t, -r, lw=1.2, color="black", ls="--")
        # scale to the settled part so the start transient does not hide it
        late = t >= min(ylim_from_s, t[-1] * 0.5)
        span = np.nanmax(np.abs(np.concatenate(
            [e[late], r[late]] + ([s[late]] if sigma_prefix is not None else []))))
        if np.isfinite(span) and span > 0:
            ax.set_ylim(-1.3 * span, 1.3 * span)
        ax.set_ylabel("%s, %s" % (AXES[k], unit.replace("mps2", "m/s²").replace("mps", "m/s")))
        ax.grid(True, lw=0.3)
    axs[0].legend(loc="upper right", fontsize=8, ncol=3)
    axs[0].set_title(title)
    axs[-1].set_xlabel("time, s")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def bias_figure(d, kind, unit, title, out):
    t = d["t_s"]
    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for k, ax in enumerate(axs):
        c = "xyz"[k]
        est = d["imu2_%s_est_%s_%s" % (kind, c, unit)]
        tru = d["imu2_%s_true_%s_%s" % (kind, c, unit)]
        sig = d["imu2_%s_sigma_%s_%s" % (kind, c, unit)]
        ax.fill_between(t, est - sig, est + sig, color="tab:blue", alpha=0.2,
                        label="estimate $\\pm1\\sigma$")
        ax.plot(t, est, lw=0.8, color="tab:blue", label="estimate")
        ax.plot(t, tru, lw=1.2, color="black", ls="--", label="truth")
        ax.set_ylabel("%s, %s" % (AXES[k], unit.replace("mps2", "m/s²").replace("degph", "°/h")))
        ax.grid(True, lw=0.3)
    axs[0].legend(loc="upper right", fontsize=8, ncol=3)
    axs[0].set_title(title)
    axs[-1].set_xlabel("time, s")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_figures(err, est, d):
    """Draws Figs. 2-5 into directory d; returns the paths written.

    err, est: the columns of errors.csv and estimates.csv by name (a numpy
    structured array from load(), or a dict of arrays: tools/plot_lcm.py).
    """
    outs = []
    spec = [
        ("disp_err", "disp_sigma", "m", "Fig. 2: displacement error (total, eq. 8.2), IMU1 axes",
         "fig2_displacement.png"),
        ("dyn_disp_err", None, "m", "Fig. 2b: dynamic displacement error (0.1 Hz high-pass)",
         "fig2b_dyn_displacement.png"),
        ("vel_err", "vel_sigma", "mps", "Fig. 3: velocity error, IMU1 axes", "fig3_velocity.png"),
    ]
    for prefix, sp, unit, title, name in spec:
        path = os.path.join(d, name)
        error_figure(err, prefix, sp, unit, title, path)
        outs.append(path)
    path = os.path.join(d, "fig4_acc_bias.png")
    bias_figure(est, "acc", "mps2", "Fig. 4: IMU2 accelerometer systematic error", path)
    outs.append(path)
    path = os.path.join(d, "fig5_gyro_bias.png")
    bias_figure(est, "gyro", "degph", "Fig. 5: IMU2 gyro systematic error", path)
    outs.append(path)
    return outs


def main(argv):
    d = argv[1] if len(argv) > 1 else "out"
    err = load(os.path.join(d, "errors.csv"))
    est = load(os.path.join(d, "estimates.csv"))
    for p in plot_figures(err, est, d):
        print("plot_sim: wrote %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
