"""Calibrate a touch log and plot each stylus's residuals per group (notebook style).

    python python/examples/calibrate_and_plot.py [TOUCHES.csv] [--out residuals.png]

Needs matplotlib (`pip install matplotlib`); runs headless (the Agg backend), writing a
PNG. Without a log it calibrates the repository's `tests/data/three-styli-noisy-abc.csv`.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # headless: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import tcpcal  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]

# %% Read and calibrate
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("touches", nargs="?", default=REPO / "tests" / "data" / "three-styli-noisy-abc.csv")
parser.add_argument("--method", default="joint")
parser.add_argument("--out", default="residuals.png")
args = parser.parse_args()

log = tcpcal.read_touch_log(args.touches)
calibration = tcpcal.calibrate(log, method=args.method)
print(calibration)
for name, tcp, std in zip(calibration.styli, calibration.tcp_mm, calibration.std_mm):
    print(f"  {name}: TCP = {np.round(tcp, 4)} mm, u = {np.round(std, 4)} mm")
for warning in calibration.warnings:
    print("  warning:", warning)

# %% Residuals per group, one panel per stylus
fig, axes = plt.subplots(len(calibration.styli), 1, figsize=(8, 2.6 * len(calibration.styli)), squeeze=False)
for ax, name in zip(axes[:, 0], calibration.styli):
    r = calibration.residuals(name)
    labels = list(dict.fromkeys(r["group"]))  # groups in order of first appearance
    x = np.array([labels.index(g) for g in r["group"]], dtype=float)
    jitter = (np.arange(len(x)) % 5 - 2) * 0.05
    residual_um = r["residual_mm"] * 1000.0
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.scatter(x + jitter, residual_um, s=14)
    ax.set_xticks(range(len(labels)), labels)
    ax.set_xlabel("group")
    ax.set_ylabel("residual (µm)")
    rms = calibration.rms_residual_mm[calibration.styli.index(name)] * 1000.0
    ax.set_title(f"stylus {name}: {args.method}, RMS {rms:.2f} µm")
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print("wrote", args.out)
