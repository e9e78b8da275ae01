"""Metrics of a run, to compare runs of the same inputs (`wiiarm replay`,
`wiiarm tune-offline`): functions of tick records (dicts as
wiiarm.telemetry decodes them), whoever produced them — a device, the twin,
a replay. A `mask` restricts a metric to some ticks (the stretches that
stress the solver, wiiarm/tuning.py)."""

from dataclasses import dataclass

import numpy as np

MOVING = 1e-3  # rad/s (m/s): slower joint motion is not counted as a reversal


@dataclass
class Metrics:
    rms_error_mm: float       # RMS of |target - end effector|
    max_lag_s: float          # longest time the end effector took to reach where the target was
    limit_hits: int           # joints newly reaching a limit
    max_joint_speed: float    # rad/s (or m/s), fastest joint
    oscillation: float        # sign changes of joint velocity per joint per second (jitter)

    def row(self):
        return (f"{self.rms_error_mm:9.2f} {self.max_lag_s:8.2f} {self.limit_hits:6d} "
                f"{self.max_joint_speed:9.3f} {self.oscillation:7.2f}")

    HEADER = "  rms mm    lag s   hits  max q'/s   osc/s"


def arrays(ticks):
    """t (s), target, ee, q as arrays."""
    t = np.array([r["t_ms"] for r in ticks], dtype=float) / 1000.0
    target = np.array([r["target"] for r in ticks], dtype=float).reshape(-1, 3)
    ee = np.array([r["ee"] for r in ticks], dtype=float).reshape(-1, 3)
    q = np.array([r["q"] for r in ticks], dtype=float).reshape(len(ticks), -1)
    return t, target, ee, q


def tick_period(t) -> float:
    """The median step of t (s); a real-time twin catching up can give two
    ticks the same t_ms, so steps of 0 are left out."""
    steps = np.diff(t)
    steps = steps[steps > 0]
    return float(np.median(steps)) if len(steps) else 0.01


def tracking_error(ticks, mask=None) -> float:
    """RMS of |target - end effector| in mm over the ticks (of `mask`)."""
    _, target, ee, _ = arrays(ticks)
    err = np.linalg.norm(target - ee, axis=1)
    if mask is not None:
        err = err[np.asarray(mask, dtype=bool)]
    return float(np.sqrt(np.mean(err ** 2))) * 1000 if len(err) else 0.0


def oscillation(ticks, mask=None) -> float:
    """Reversals of joint velocity (sign changes, ignoring motion slower than
    MOVING) per joint per second, over the ticks (of `mask`: only steps and
    reversals whose ticks are all in it count, and its time)."""
    t, _, _, q = arrays(ticks)
    if len(q) < 3:
        return 0.0
    dt = tick_period(t)
    steps = np.diff(t)
    dq = np.diff(q, axis=0) / np.where(steps > 0, steps, dt)[:, None]
    s = np.sign(dq) * (np.abs(dq) > MOVING)
    flips = (s[1:] * s[:-1]) < 0                  # (n-2, joints): reversal at tick i+1
    if mask is None:
        duration = max(t[-1] - t[0], dt)
    else:
        m = np.asarray(mask, dtype=bool)
        inside = m[:-2] & m[1:-1] & m[2:]
        flips = flips[inside]
        duration = max(float(np.count_nonzero(m)) * dt, dt)
    return float(np.count_nonzero(flips)) / (q.shape[1] * duration)


def metrics(ticks, reach_tol=0.005, horizon_s=5.0, mask=None) -> Metrics:
    """The Metrics of a run (see the fields); with `mask`, of those ticks
    only (lag is then left out: 0)."""
    t, target, ee, q = arrays(ticks)
    err = np.linalg.norm(target - ee, axis=1)
    dt = tick_period(t)
    m = np.ones(len(t), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)

    max_lag = 0.0
    if mask is None and len(t):
        # Lag: for each tick, how long until the end effector is within
        # reach_tol of where the target was then (capped at horizon_s; ticks
        # already within tolerance count 0). Vectorised over a sliding window.
        window = max(1, int(horizon_s / dt))
        lag = np.zeros(len(t))
        pending = err > reach_tol
        for shift in range(1, window + 1):
            if not pending.any():
                break
            idx = np.nonzero(pending)[0]
            idx = idx[idx + shift < len(t)]
            hit = np.linalg.norm(ee[idx + shift] - target[idx], axis=1) <= reach_tol
            lag[idx[hit]] = t[idx[hit] + shift] - t[idx[hit]]
            pending[idx[hit]] = False
        lag[pending] = horizon_s
        max_lag = float(lag.max())

    masks = np.array([r["limit_mask"] for r in ticks], dtype=int)
    previous = np.concatenate(([0], masks[:-1])) if len(masks) else masks
    newly = masks & ~previous
    hits = sum(bin(int(v)).count("1") for v in newly[m[:len(newly)]])
    if len(q) > 1:
        steps = np.diff(t)
        dq = np.abs(np.diff(q, axis=0)) / np.where(steps > 0, steps, dt)[:, None]
        both = m[1:] & m[:-1]
        max_speed = float(dq[both].max()) if both.any() else 0.0
    else:
        max_speed = 0.0
    return Metrics(tracking_error(ticks, mask), max_lag, hits, max_speed, oscillation(ticks, mask))


def compare(recorded, replayed):
    """Largest per-tick differences between two runs of the same ticks."""
    n = min(len(recorded), len(replayed))
    if n == 0:
        return {"ticks": 0}
    q_a = np.array([r["q"] for r in recorded[:n]])
    q_b = np.array([r["q"] for r in replayed[:n]])
    ee_a = np.array([r["ee"] for r in recorded[:n]])
    ee_b = np.array([r["ee"] for r in replayed[:n]])
    return {"ticks": n, "max_q_diff": float(np.abs(q_a - q_b).max()),
            "max_ee_diff_m": float(np.linalg.norm(ee_a - ee_b, axis=1).max()),
            "length_mismatch": len(recorded) != len(replayed)}
