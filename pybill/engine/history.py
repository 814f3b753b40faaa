"""The lazy history of a ``Population``: ``gather`` copies no history
rows; ``Population.history`` composes the gather indices instead.

The device keeps a ring of ``history_len`` rows of phase points (row r at
``hk[r * stride ...]``); ``LazyHistory`` remembers which generation (the
population between two gathers) wrote each row, and the chain of gather
maps that leads from a row's generation to the current one.
"""
from __future__ import annotations

import numpy as np

from ..errors import InternalError

__all__ = ["LazyHistory"]


class LazyHistory:
    """Bookkeeping of the lazy history: which generation recorded each ring
    row, and the gather maps needed to find, for a current slot, the slot its
    ancestor had when a row was recorded.

    Generation g is the population between gather g and gather g + 1 (g = 0
    before the first gather). ``maps`` is a chain of (g_from, g_to, idx) with
    idx (n_to,) int32: slot i of generation g_to descends from slot idx[i] of
    generation g_from; consecutive entries link (g_to of one = g_from of the
    next), the last ends at the current generation. Gathers between which no
    row was recorded are composed into one entry at once, and entries older
    than the oldest row in use are dropped, so there are at most
    min(history_len, gathers) entries: <= 4 * N * history_len bytes."""

    def __init__(self, H):
        self.H = H
        self.gen = 0
        self.row_gen = np.full(H, -1, np.int64)  # generation that wrote each ring row (-1: none)
        self.maps = []

    def recorded(self, rows, gen):
        self.row_gen[rows] = gen
        self._prune()

    def gathered(self, idx):
        idx = np.asarray(idx)
        g = self.gen
        self.gen = g + 1
        if not np.any(self.row_gen >= 0):
            return  # nothing recorded that could need this map
        if self.maps and self.maps[-1][1] == g and not np.any(self.row_gen == g):
            g0, _, prev = self.maps[-1]  # no row of generation g: compose the two gathers
            self.maps[-1] = (g0, g + 1, prev[idx])
        else:
            self.maps.append((g, g + 1, idx.astype(np.int32)))
        self._prune()

    def materialized(self):
        """The ring was rewritten in the current slot order."""
        self.row_gen[self.row_gen >= 0] = self.gen
        self.maps = []

    def _prune(self):
        live = self.row_gen[self.row_gen >= 0]
        if live.size == 0:
            self.maps = []
            return
        lo = int(live.min())
        while self.maps and self.maps[0][0] < lo:
            self.maps.pop(0)

    def compose(self, raw, rows, n, cols=None):
        """raw: two (H, stride) ring arrays; rows (m,) ring rows wanted, in
        order; cols (S,) current slots wanted (default: all n). Returns two
        (m, S) arrays: row j, column i = ring row rows[j] at the slot of
        current walker cols[i]'s ancestor at its recording time. One
        vectorised take per gather map and per row; no loop over walkers."""
        rows = np.asarray(rows)
        ncol = n if cols is None else len(cols)
        outs = [np.zeros((rows.size, ncol), a.dtype) for a in raw]  # never-recorded rows: 0
        rg = self.row_gen[rows]
        todo = rg >= 0
        c = None if cols is None else np.asarray(cols, np.int64)  # None: identity (current generation)
        gen = self.gen
        for g_from, g_to, idx in [(gen, gen, None)] + self.maps[::-1]:
            if idx is not None:
                if g_to != gen:  # pragma: no cover - invariant of gathered()
                    raise InternalError("lazy history: broken chain of gather maps")
                c = idx if c is None else idx[c]
                gen = g_from
            sel = np.flatnonzero(todo & (rg == gen))
            if sel.size:
                ci = None if c is None else c.astype(np.intp)  # (once per map, not per take)
                for a, o in zip(raw, outs):
                    for j in sel:  # (a loop over rows; each row one vectorised take)
                        if ci is None:
                            o[j] = a[rows[j], :n]
                        else:
                            np.take(a[rows[j]], ci, out=o[j])
                todo[sel] = False
            if not todo.any():
                break
        if todo.any():  # pragma: no cover - _prune keeps every map a live row needs
            raise InternalError("lazy history: a recorded row is older than the gather maps")
        return outs[0], outs[1]
