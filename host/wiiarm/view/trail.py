"""The tip's trail: every record's end-effector point, drawn without ever
resending what the browser already has.

The points are kept in a growing array (12 bytes a record: an hour at
100 Hz is 4 MB). Drawing shows the first n points as line segments in
blocks: big blocks of BIG segments once complete, small blocks of SMALL
segments inside the big block being filled, and one short tail that is the
only node resent each frame (at most SMALL segments). So a frame costs the
same after an hour as after a second, and the browser draws a few hundred
nodes at most. Scrubbing a log back hides blocks and shows them again; the
view never thins the trail out.
"""

import threading

import numpy as np

SMALL = 256              # segments per small block (and at most in the tail)
BIG = SMALL * 16         # segments per big block


class PointStore:
    """Append-only (n, 3) float32 points, safe to append from one thread
    while another reads a prefix."""

    def __init__(self, capacity=4096):
        self._a = np.zeros((capacity, 3), dtype=np.float32)
        self._n = 0
        self._lock = threading.Lock()

    def __len__(self):
        return self._n

    def append(self, points):
        p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        with self._lock:
            need = self._n + len(p)
            if need > len(self._a):
                grown = np.zeros((max(need, 2 * len(self._a)), 3), dtype=np.float32)
                grown[:self._n] = self._a[:self._n]
                self._a = grown
            self._a[self._n:need] = p
            self._n = need

    def view(self):
        """The points so far (a view: valid until the next append grows it)."""
        with self._lock:
            return self._a[:self._n]

    def clear(self):
        with self._lock:
            self._n = 0


def _segments(points, start, stop):
    """Segments start..stop-1 (segment i joins point i and i + 1), (k, 2, 3)."""
    p = points[start:stop + 1]
    return np.stack([p[:-1], p[1:]], axis=1)


class TrailDrawing:
    """Shows the first n points of an array in the scene under `name`."""

    def __init__(self, scene, name, color, thickness=2.0):
        self.scene = scene
        self.name = name
        self.color = color
        self.thickness = thickness
        self.big = {}      # block index -> handle (segments [k BIG, (k + 1) BIG))
        self.small = {}    # block index -> handle (segments [k SMALL, (k + 1) SMALL))
        self.tail = None
        self.tail_span = None  # (start, stop) the tail shows
        self.shown = 0      # segments shown

    def _add(self, key, segs):
        return self.scene.add_line_segments(f"{self.name}/{key}", segs, self.color,
                                            thickness=self.thickness, thickness_units="screen")

    def clear(self):
        for h in [*self.big.values(), *self.small.values(), *([self.tail] if self.tail else [])]:
            h.remove()
        self.big, self.small, self.tail, self.tail_span, self.shown = {}, {}, None, None, 0

    def show(self, points, n):
        """Draws points[:n] (n - 1 segments)."""
        segs = max(0, min(n, len(points)) - 1)
        if segs == self.shown:
            return
        full_big = segs // BIG
        for k, h in self.big.items():
            h.visible = k < full_big
        for k in range(full_big):
            if k not in self.big:
                self.big[k] = self._add(f"b{k}", _segments(points, k * BIG, (k + 1) * BIG))
        # Small blocks only inside the big block being filled.
        first_small = full_big * (BIG // SMALL)
        full_small = segs // SMALL
        for k in list(self.small):
            if k < first_small or k >= first_small + BIG // SMALL:
                self.small.pop(k).remove()
            else:
                self.small[k].visible = k < full_small
        for k in range(first_small, full_small):
            if k not in self.small:
                self.small[k] = self._add(f"s{k}", _segments(points, k * SMALL, (k + 1) * SMALL))
        # The tail: what is not in a complete block.
        start = full_small * SMALL
        if segs > start:
            span = (start, segs)
            if self.tail is None:
                self.tail = self._add("tail", _segments(points, start, segs))
            elif span != self.tail_span:
                self.tail.points = _segments(points, start, segs)
                self.tail.visible = True
            self.tail_span = span
        elif self.tail is not None:
            self.tail.visible = False
            self.tail_span = None
        self.shown = segs
