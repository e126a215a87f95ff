#!/usr/bin/env python3
"""Figures for ikinqp-report: reads the CSV series in DIR, writes PNGs there.

  report_plots.py DIR

cycle_time_hist.png  CPU time per cycle (cycles that solved a QP)
jerk_hist.png        jerk of the joint references, with the paper's smooth and rough profiles
fft.png              amplitude spectrum of the measured joint positions (DC removed, 0-5 Hz)
ee_tracking.png      end-effector tracking errors reported in STATUS

Exit 3 when numpy or matplotlib is missing (ikinqp-report then tries another interpreter).
"""
import csv
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    print(f"report_plots.py: {sys.executable} lacks numpy or matplotlib ({e}): "
          "ikinqp-report tries the next python3", file=sys.stderr)
    sys.exit(3)

V_MAX = 1.39  # paper's reference velocity amplitude [rad/s]
T_SINE = 5.0  # smooth profile period [s]
DT_REF = 0.002  # paper's differentiation step [s]


def read(path):
    """Columns of a CSV as float arrays (empty cells: NaN); non-numeric columns dropped."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(header):
        try:
            cols[name] = np.array([float(r[i]) if r[i] != "" else np.nan for r in body])
        except ValueError:
            continue
    return cols


def jerk_of_velocity(v):
    return np.diff(v, 2) / DT_REF**2


def reference_jerks():
    t = np.arange(0.0, 4 * T_SINE, DT_REF)
    smooth = jerk_of_velocity(V_MAX * np.sin(2 * np.pi * t / T_SINE))
    rough = jerk_of_velocity(np.random.default_rng(1).uniform(-V_MAX, V_MAX, t.size))
    return smooth, rough


def cycle_time_hist(d, out):
    c = read(os.path.join(d, "cycles.csv"))
    if "cycle_time_ms" not in c:
        return None
    ms = c["cycle_time_ms"][np.isin(c["outcome"], [0, 1, 2])]
    if ms.size == 0:
        return None
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.hist(ms, bins=100, color="tab:blue")
    ax.axvline(np.median(ms), color="k", ls="--", label=f"median {np.median(ms):.3f} ms")
    ax.set(xlabel="CPU time per cycle [ms]", ylabel="cycles",
           title=f"Cycle time, {ms.size} cycles that solved a QP")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def jerk_hist(d, out):
    c = read(os.path.join(d, "jerk.csv"))
    cols = [v for k, v in c.items() if k.endswith("_jerk_rad_s3")]
    if not cols:
        return None
    j = np.concatenate(cols)
    j = j[np.isfinite(j)]
    if j.size == 0:
        return None
    smooth, rough = reference_jerks()
    top = max(np.abs(j).max(), np.abs(rough).max()) * 1.5
    lin = 1e-2
    edges = np.logspace(np.log10(lin), np.log10(top), 60)
    bins = np.concatenate([-edges[::-1], [0.0], edges])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.hist(j, bins=bins, color="tab:blue", label=f"joint references ({j.size} samples)")
    ax.set_xscale("symlog", linthresh=lin)
    ax.set_yscale("log")
    for ref, colour, name in ((smooth, "tab:green", "smooth"), (rough, "tab:red", "rough")):
        for x, style in ((ref.min(), "--"), (ref.max(), "-")):
            ax.axvline(x, color=colour, ls=style, label=f"{name} {'min' if style == '--' else 'max'} {x:.3g}")
    ax.set(xlabel="jerk [rad/s^3] (symlog)", ylabel="samples",
           title="Reference jerk; paper profiles: smooth = sinusoid 5 s, rough = uniform random,\n"
                 f"velocity amplitude {V_MAX} rad/s, differentiated twice at {DT_REF * 1e3:.0f} ms")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def fft_plot(d, out):
    c = read(os.path.join(d, "joints.csv"))
    meas = [k for k in c if k.endswith("_q_meas_rad")]
    if "t_s" not in c or not meas:
        return None
    q = np.stack([c[k] for k in meas], axis=1)
    keep = np.all(np.isfinite(q), axis=1)
    q, t = q[keep], c["t_s"][keep]
    if q.shape[0] < 16:
        return None
    dt = float(np.median(np.diff(t)))
    if dt <= 0:
        return None
    q = q - q.mean(axis=0)
    amp = np.abs(np.fft.rfft(q, axis=0)).mean(axis=1) * 2.0 / q.shape[0]
    f = np.fft.rfftfreq(q.shape[0], dt)
    sel = (f > 0) & (f <= 5.0)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(f[sel], amp[sel])
    ax.set_yscale("log")
    ax.set(xlabel="frequency [Hz]", ylabel="amplitude [rad]",
           title=f"Measured joint positions, DC removed, mean over {len(meas)} joints\n"
                 f"({q.shape[0]} samples at {dt * 1e3:.3f} ms)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def ee_tracking(d, out):
    c = read(os.path.join(d, "ee_tracking.csv"))
    pos = [k for k in c if k.endswith("_position_error_m")]
    if not pos or c["cycle"].size == 0:
        return None
    t = (c["utime_us"] - c["utime_us"][0]) * 1e-6
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for k in pos:
        arm = k[: -len("_position_error_m")]
        a.plot(t, c[k] * 1e3, label=arm)
        b.plot(t, np.degrees(c[arm + "_orientation_error_rad"]), label=arm)
    a.set(ylabel="position [mm]", title="End effector: reference vs desired pose (STATUS)")
    b.set(ylabel="orientation [deg]", xlabel="time [s]")
    a.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def compare_plot(d, out):
    """ikinqp-report --compare: the largest |q_ref(A) - q_ref(B)| per cycle over time."""
    c = read(os.path.join(d, "compare.csv"))
    if not c or c["cycle"].size == 0:
        return None
    fig, ax = plt.subplots(figsize=(8, 3.5))
    diff = c["max_q_ref_diff_rad"]
    ax.plot(c["time_s"], np.maximum(diff, 1e-18), lw=0.8)
    ax.set_yscale("log")
    ax.set(xlabel="time [s] (A's COMMAND.utime)", ylabel="max |q_ref A - q_ref B| [rad]",
           title="Difference of the two runs' references (0 shown at 1e-18)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    made = []
    if os.path.exists(os.path.join(d, "compare.csv")):
        made = ["compare.png"] if compare_plot(d, os.path.join(d, "compare.png")) else []
        print("report_plots.py: wrote " + (", ".join(made) if made else "nothing"), file=sys.stderr)
        return 0
    for name, fn in (("cycle_time_hist.png", cycle_time_hist), ("jerk_hist.png", jerk_hist),
                     ("fft.png", fft_plot), ("ee_tracking.png", ee_tracking)):
        path = fn(d, os.path.join(d, name))
        if path:
            made.append(name)
        else:
            print(f"report_plots.py: {name}: no data", file=sys.stderr)
    print("report_plots.py: wrote " + (", ".join(made) if made else "nothing"), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
