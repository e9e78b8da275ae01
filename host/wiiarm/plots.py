"""Plots of a session (twin run, recording or replay), after figure 6.2 of the
source thesis: target against end-effector path, and joint angles against
their limits. matplotlib with the Agg backend: files only, works headless."""

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from wiiarm.cli import UserError  # noqa: E402
from wiiarm.protocol import MODE_NAMES  # noqa: E402,F401  (the firmware's names)
from wiiarm.safe_write import check_writable, replace_atomically  # noqa: E402


def _arrays(ticks):
    t = np.array([r["t_ms"] for r in ticks], dtype=float) / 1000.0
    target = np.array([r["target"] for r in ticks], dtype=float)
    ee = np.array([r["ee"] for r in ticks], dtype=float)
    q = np.array([r["q"] for r in ticks], dtype=float)
    return t, target, ee, q


def _format(path) -> str:
    return Path(path).suffix[1:].lower() or "png"


def check_output(path) -> None:
    """Fails before any work when `path` cannot be written as a plot: its
    directory is missing or read-only, or matplotlib has no such format."""
    fmt = _format(path)
    supported = plt.figure().canvas.get_supported_filetypes()
    plt.close("all")
    if fmt not in supported:
        raise UserError(f"cannot write {path}: no plot format {fmt!r} "
                        f"(use one of {', '.join(sorted(supported))})")
    check_writable(path)


def joint_display(arm, q):
    """Joint values in arm-file units (deg for revolute, m for prismatic)."""
    out = q.copy()
    for i, j in enumerate(arm.joints):
        if j.type == "revolute":
            out[:, i] = np.degrees(q[:, i])
    return out


def plot_session(ticks, arm, out_path, title, other=None, other_label="replay"):
    """One PNG: xyz target vs end effector over time, tracking error, the
    path seen from the side (x-z) and from above (x-y), and every joint with
    its limits. `other`: a second run of the same ticks to overlay."""
    t, target, ee, q = _arrays(ticks)
    n = len(arm.joints)
    rows = 2 + math.ceil(n / 2)
    fig = plt.figure(figsize=(13, 3.0 * rows))
    gs = fig.add_gridspec(rows, 2)
    colors = ("tab:red", "tab:green", "tab:blue")

    ax = fig.add_subplot(gs[0, 0])
    for k, name in enumerate("xyz"):
        ax.plot(t, target[:, k], "--", color=colors[k], lw=1, label=f"target {name}")
        ax.plot(t, ee[:, k], "-", color=colors[k], lw=1.5, label=f"end effector {name}")
    _shade_modes(ax, ticks, t)
    ax.set_ylabel("position (m)")
    ax.legend(fontsize=7, ncol=3, loc="best")
    ax.grid(True)

    ax = fig.add_subplot(gs[1, 0], sharex=ax)
    err = np.linalg.norm(target - ee, axis=1) * 1000
    ax.plot(t, err, color="k", lw=1, label="|target − end effector|")
    if other is not None:
        _, o_target, o_ee, _ = _arrays(other)
        ax.plot(t[:len(o_ee)], np.linalg.norm(o_target - o_ee, axis=1) * 1000, color="tab:orange",
                lw=1, label=f"{other_label}")
    ax.set_ylabel("tracking error (mm)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True)

    ax = fig.add_subplot(gs[0, 1])
    ax.plot(target[:, 0], target[:, 2], "--", color="0.5", lw=1, label="target")
    ax.plot(ee[:, 0], ee[:, 2], color="tab:blue", lw=1.5, label="end effector")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("side view", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    ax.grid(True)

    ax = fig.add_subplot(gs[1, 1])
    ax.plot(target[:, 0], target[:, 1], "--", color="0.5", lw=1, label="target")
    ax.plot(ee[:, 0], ee[:, 1], color="tab:blue", lw=1.5, label="end effector")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("top view", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)

    qd = joint_display(arm, q)
    od = joint_display(arm, _arrays(other)[3]) if other is not None else None
    for i, j in enumerate(arm.joints):
        ax = fig.add_subplot(gs[2 + i // 2, i % 2])
        ax.plot(t, qd[:, i], color="tab:purple", lw=1.5, label="recorded" if other else j.name)
        if od is not None:
            ax.plot(t[:len(od)], od[:, i], "--", color="tab:orange", lw=1, label=other_label)
        unit = "deg" if j.type == "revolute" else "m"
        if j.limited:
            for lim in (j.min, j.max):
                ax.axhline(lim, color="tab:red", lw=1, ls=":")
        ax.set_ylabel(f"{j.name} ({unit})")
        ax.grid(True)
        if i >= n - 2:
            ax.set_xlabel("time (s)")
        if od is not None and i == 0:
            ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    try:
        with replace_atomically(out_path, "wb") as f:  # a failed write keeps the old plot
            fig.savefig(f, format=_format(out_path), dpi=90)
    finally:
        plt.close(fig)


def _shade_modes(ax, ticks, t):
    """Light background per mode, so a reader sees when the mode changed."""
    shades = {0: None, 1: "0.93", 2: "0.86"}
    start = 0
    for i in range(1, len(ticks) + 1):
        if i == len(ticks) or ticks[i]["mode"] != ticks[start]["mode"]:
            shade = shades.get(ticks[start]["mode"])
            if shade:
                ax.axvspan(t[start], t[i - 1], color=shade, lw=0)
            start = i
