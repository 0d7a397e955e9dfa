#!/usr/bin/env python3
"""Seeded static IMU recording with known noise (for test/host/noise.sh).

    gen_static.py OUT.csv [--seed S] [--rate HZ] [--duration S] [--lcm OUT.lcm --types DIR]

Each axis: white noise of density N (per-sample sigma N sqrt(fs)), flicker
noise of bias instability B (one-sided PSD B^2 / (pi f): Allan floor
0.664 B), rate random walk K (random walk of diffusion K^2: AVAR K^2 tau / 3),
plus a constant bias and, on the accelerometers, gravity on y (ACS: Y up).
Prints the true figures as JSON (the keys of vpms-noise --json).
"""
import json
import math
import sys

import numpy as np

# gyro (rad/s), acc (m/s^2); chosen so that white noise rules below ~1 s,
# the floor between ~1 s and ~30 s, rate random walk above (5 h at 10 Hz).
TRUTH = {
    "gyro_white_rad_s_sqrthz": [6e-05, 8e-05, 5e-05],
    "gyro_bias_instability_rad_s": [9.04e-05, 0.00012, 7.53e-05],
    "gyro_rrw_rad_s2_sqrthz": [1.9e-05, 2.53e-05, 1.58e-05],
    "acc_white_mps2_sqrthz": [0.001, 0.0012, 0.0008],
    "acc_bias_instability_mps2": [0.00151, 0.00181, 0.0012],
    "acc_rrw_mps3_sqrthz": [0.000316, 0.000379, 0.000253],
}


def flicker(rng, n, fs, B):
    w = rng.standard_normal(n)
    W = np.fft.rfft(w)
    f = np.fft.rfftfreq(n, 1.0 / fs)
    gain = np.zeros_like(f)
    S = B * B / (math.pi * f[1:])        # one-sided PSD of the flicker
    gain[1:] = np.sqrt(S / (2.0 / fs))   # white N(0,1) has one-sided PSD 2/fs
    return np.fft.irfft(W * gain, n)


def axis(rng, n, fs, N, B, K, bias):
    white = N * math.sqrt(fs) * rng.standard_normal(n)
    rrw = np.cumsum(K / math.sqrt(fs) * rng.standard_normal(n))
    return bias + white + flicker(rng, n, fs, B) + rrw


def main(argv):
    out = argv[0]
    opts = dict(zip(argv[1::2], argv[2::2]))
    seed = int(opts.get("--seed", 1))
    fs = float(opts.get("--rate", 10))
    T = float(opts.get("--duration", 18000))
    n = int(round(fs * T))
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    cols = [t]
    for kind, bias in (("gyro", (1e-4, -2e-4, 3e-4)), ("acc", (0.01, 9.80665, -0.02))):
        unit = "rad_s" if kind == "gyro" else "mps2"
        for k in range(3):
            N = TRUTH["%s_white_%s_sqrthz" % (kind, unit)][k]
            B = TRUTH["%s_bias_instability_%s" % (kind, unit)][k]
            K = TRUTH["gyro_rrw_rad_s2_sqrthz" if kind == "gyro" else "acc_rrw_mps3_sqrthz"][k]
            cols.append(axis(rng, n, fs, N, B, K, bias[k]))
    d = np.column_stack(cols)
    np.savetxt(out, d, delimiter=",", fmt="%.9g", header="t_s,gx,gy,gz,ax,ay,az", comments="")
    if "--lcm" in opts:
        sys.path.insert(0, opts["--types"])
        import lcm
        from vpms import imu_msg_t
        log = lcm.EventLog(opts["--lcm"], "w", overwrite=True)
        m = imu_msg_t()
        for j in range(n):
            m.t_us = int(round(t[j] * 1e6))
            m.seq = j
            m.sensor_id = 0
            m.w_body_rad_s = list(d[j, 1:4])
            m.f_body_mps2 = list(d[j, 4:7])
            m.status = 0
            log.write_event(m.t_us, "VPMS_IMU1", m.encode())
        log.close()
    json.dump(TRUTH, sys.stdout)
    print()


if __name__ == "__main__":
    main(sys.argv[1:])
