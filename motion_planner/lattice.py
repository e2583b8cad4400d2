"""Search state storage and the duplicate-detection lattice as numpy arrays.

A search creates tens of thousands of states a second; keeping them in arrays lets one expansion add
all its surviving children, and settle which of them take a lattice cell, in a handful of array
operations instead of a Python loop over every child.
"""

import numpy as np

FIELDS = (
    ("x", np.float64),
    ("y", np.float64),
    ("h", np.float64),
    ("t", np.float64),
    ("g", np.float64),
    ("motion", np.int64),
    ("parent", np.int64),
    ("turn", np.float64),
    ("speed", np.float64),
    ("slot", np.int64),
    ("estimate", np.float64),
    ("passed", np.int64),
)


class States:
    """Parallel growable arrays, one entry per search state (index = state id)."""

    # one array per FIELDS entry, made in __init__
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    t: np.ndarray
    g: np.ndarray
    motion: np.ndarray
    parent: np.ndarray
    turn: np.ndarray
    speed: np.ndarray
    slot: np.ndarray
    estimate: np.ndarray
    passed: np.ndarray

    def __init__(self, capacity=1024):
        self.count = 0
        for name, dtype in FIELDS:
            setattr(self, name, np.empty(capacity, dtype))

    def _reserve(self, extra):
        capacity = len(self.x)
        if self.count + extra <= capacity:
            return
        capacity = max(2 * capacity, self.count + extra)
        for name, _ in FIELDS:
            old = getattr(self, name)
            new = np.empty(capacity, old.dtype)
            new[: self.count] = old[: self.count]
            setattr(self, name, new)

    def add(self, **values):
        """Append one state; returns its id."""
        self._reserve(1)
        index = self.count
        for name, _ in FIELDS:
            getattr(self, name)[index] = values.get(name, -1)
        self.count += 1
        return index

    def extend(self, **arrays):
        """Append states given as equal-length arrays; returns their ids."""
        n = len(arrays["x"])
        self._reserve(n)
        start = self.count
        for name, _ in FIELDS:
            getattr(self, name)[start : start + n] = arrays.get(name, -1)
        self.count += n
        return np.arange(start, start + n)


class Lattice:
    """Cell code -> slot, by open addressing in numpy; each slot holds the best f and the state holding it.

    Codes are non-negative int64 (a mixed-radix number of the cell's coordinates, so distinct cells
    never share one); lookups of a whole batch run as a few vectorised probes.
    """

    EMPTY = -1
    MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing

    def __init__(self, bits=14):
        self.used = 0
        self.best_f = np.empty(1 << (bits - 1))
        self.best_id = np.empty(1 << (bits - 1), np.int64)
        self._allocate(bits)

    def _allocate(self, bits):
        self.bits = bits
        self.keys = np.full(1 << bits, self.EMPTY, np.int64)
        self.slot_at = np.empty(1 << bits, np.int64)

    def _home(self, codes):
        hashed = codes.astype(np.uint64) * self.MULTIPLIER  # wraps modulo 2**64 (arrays do not warn)
        return (hashed >> np.uint64(64 - self.bits)).astype(np.int64)

    def _grow(self, needed):
        bits = self.bits
        while 2 * needed > (1 << bits):
            bits += 1
        if bits == self.bits:
            return
        occupied = self.keys != self.EMPTY
        codes, slots = self.keys[occupied], self.slot_at[occupied]
        self._allocate(bits)
        self._probe(codes, slots)
        capacity = 1 << (bits - 1)
        for name in ("best_f", "best_id"):
            old = getattr(self, name)
            new = np.empty(capacity, old.dtype)
            new[: self.used] = old[: self.used]
            setattr(self, name, new)

    def slots(self, codes):
        """Slots of distinct codes, adding the ones not seen yet (their best f is +inf)."""
        codes = np.asarray(codes, np.int64)
        self._grow(self.used + len(codes))
        return self._probe(codes)

    def _probe(self, codes, given=None):
        """Each distinct code's slot; an absent code claims the first empty place on its probe path and
        takes the slot ``given`` for it (re-inserting after growth) or the next unused one."""
        mask = (1 << self.bits) - 1
        position = self._home(codes)
        result = np.empty(len(codes), np.int64)
        pending = np.arange(len(codes))
        while len(pending):
            p = position[pending]
            keys = self.keys[p]
            found = keys == codes[pending]
            result[pending[found]] = self.slot_at[p[found]]
            empty = keys == self.EMPTY
            if empty.any():
                place, claim = p[empty], pending[empty]
                self.keys[place] = codes[claim]  # several may claim one place: the last write wins it
                won = self.keys[place] == codes[claim]
                winners = claim[won]
                if given is None:
                    slots = np.arange(self.used, self.used + len(winners))
                    self.best_f[slots] = np.inf
                    self.best_id[slots] = -1
                    self.used += len(winners)
                else:
                    slots = given[winners]
                self.slot_at[place[won]] = slots
                result[winners] = slots
                found[np.nonzero(empty)[0][won]] = True
            taken = ~found & ~empty  # another code sits here: probe on (losers of a claim look again)
            position[pending[taken]] = (position[pending[taken]] + 1) & mask
            pending = pending[~found]
        return result
