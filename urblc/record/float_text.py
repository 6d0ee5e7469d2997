"""C's ``%.9g`` for whole float tables at once: the text of a run's CSV rows.

``format_rows(table)`` gives exactly the text ``np.savetxt(fmt="%.9g", delimiter=",")``
writes (nine significant digits; -0 written as 0), several times faster: numpy's
``savetxt`` formats one Python float at a time.
"""

from __future__ import annotations

import functools
from fractions import Fraction

import numpy as np

# Each value becomes its C "%.9g" text in a 16-byte record (two little-endian 64-bit words,
# unused bytes 0), then the zero bytes are dropped. For 1e-99 <= |x| < 1e99: the decimal
# exponent e comes exactly from the binary one and a table of the least double >= 10^e;
# m = round(|x|·10^(8-e)) is the nine-digit mantissa (the product is within 3e-7 of the
# exact one, so unless it is within 1e-5 of a rounding tie m is what C rounds to); %g then
# writes m's digits with a '.' (fixed notation for -4 <= e <= 8), a '-' / '0.000' prefix and
# an 'e±XX' suffix, trailing zeros dropped. Values outside that range, non-finite ones and
# near-ties (about 1 in 50 000) go through Python's own '%.9g', their whole row with them.

_EMAX = 99  # |e| handled by the vector path
_OFF = _EMAX + 1  # table index of exponent e: e + _OFF
_BLOCK = 4096  # values formatted at once (their temporaries stay in the CPU's caches)
_ALL = (1 << 64) - 1


def _word(text: str) -> int:
    """Up to 8 ASCII characters as a little-endian 64-bit word (first character lowest)."""
    return int.from_bytes(text.encode("ascii").ljust(8, b"\0"), "little")


def _least_double_at_least(e: int) -> float:
    exact = Fraction(10) ** e
    d = float(exact)
    return d if Fraction(d) >= exact else float(np.nextafter(d, np.inf))


def _fixed(e: int) -> bool:
    """Whether %.9g writes exponent e in fixed notation."""
    return -4 <= e <= 8


def _floor_log10_pow2(k: int) -> int:
    """floor(log10(2^k)), exactly."""
    return len(str(2**k)) - 1 if k >= 0 else -len(str(2**-k))


class _Tables:
    """Lookup tables of ``format_rows`` (built once, on first use)."""

    def __init__(self) -> None:
        exps = range(-_OFF, _EMAX + 3)
        u64 = np.uint64
        self.ne = len(exps)
        # by e + _OFF
        self.thr_next = np.array([_least_double_at_least(e + 1) for e in exps])
        self.scale = np.array([float(Fraction(10) ** (8 - e)) for e in exps])
        self.suffix = np.array(
            [(0 if _fixed(e) else _word(f"e{e:+03d}")) | (ord(",") << 32) for e in exps],
            dtype=u64,
        )
        # by biased binary exponent: floor(log10) of the binade's low end (or of 1)
        self.exp_index = np.array(
            [
                min(max(_floor_log10_pow2(b - 1023), -_OFF), _EMAX) + _OFF if b else _OFF
                for b in range(2048)
            ],
            dtype=np.intp,
        )
        self.digits3 = np.array([_word(f"{i:03d}") for i in range(1000)], dtype=u64)
        self.zeros = u64(_word("0" * 8))
        # by (e + _OFF) · 10 + significant digits (0: the value 0)
        trunc_lo, trunc_hi, keep, dot_lo, dot_hi, shift = ([] for _ in range(6))
        for e in exps:
            f = _fixed(e)
            for nd in range(10):
                if nd == 0:
                    kept, p = 1, 0
                elif f and e >= 0:
                    kept, p = max(nd, e + 1), (e + 1 if nd > e + 1 else 0)
                elif f:
                    kept, p = nd, 0
                else:
                    kept, p = nd, (1 if nd > 1 else 0)
                trunc_lo.append(_ALL if kept >= 8 else (1 << (8 * kept)) - 1)
                trunc_hi.append(0xFF if kept == 9 else 0)
                if 0 < p <= 7:  # a '.' after p digits of the low word
                    keep.append((1 << (8 * p)) - 1)
                    dot_lo.append(ord(".") << (8 * p))
                    dot_hi.append(0)
                else:  # none, or after the eighth digit
                    keep.append(_ALL)
                    dot_lo.append(0)
                    dot_hi.append(ord(".") if p == 8 else 0)
                shift.append(8 if p else 0)
        self.trunc_lo, self.trunc_hi, self.keep, self.dot_lo, self.dot_hi, self.shift = (
            np.array(v, dtype=u64) for v in (trunc_lo, trunc_hi, keep, dot_lo, dot_hi, shift)
        )
        # by (e + _OFF) + negative · ne: '-' and fixed notation's '0.000'
        prefixes = [
            ("-" if neg else "") + ("0." + "0" * (-e - 1) if _fixed(e) and e < 0 else "")
            for neg in (0, 1)
            for e in exps
        ]
        self.prefix = np.array([_word(p) for p in prefixes], dtype=u64)
        self.prefix_bits = np.array([8 * len(p) for p in prefixes], dtype=u64)
        self.prefix_carry = np.array([63 - 8 * len(p) for p in prefixes], dtype=u64)


@functools.cache
def _tables() -> _Tables:
    return _Tables()


def _format_block(x: np.ndarray, newline: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Records of the values x into ``out`` (len(x), 2); the mask of those left undone.

    ``newline``: per value, 0 (a ',' follows) or ord('\\n') ^ ord(',').
    """
    T = _tables()
    u1, u8, u16, u24, u48, u56 = (np.uint64(b) for b in (1, 8, 16, 24, 48, 56))
    a = np.abs(x)
    ok = (a < 1e99) & ((a >= 1e-99) | (a == 0))
    a = np.where(ok, a, 1.0)
    ei = T.exp_index[a.view(np.int64) >> 52]
    ei += a >= T.thr_next[ei]  # now exactly floor(log10 a) + _OFF
    s = a * T.scale[ei]
    r = np.rint(s)
    undone = ~ok
    undone |= np.abs(s - r) > 0.5 - 1e-5  # near a tie: C's exact rounding decides
    m = r.astype(np.int64)
    top = m == 1_000_000_000  # rounded up to the next power of ten
    m[top] = 100_000_000
    ei += top
    hi3 = m // 1_000_000
    m -= hi3 * 1_000_000
    mid3 = m // 1000
    m -= mid3 * 1000
    w = T.digits3[m]
    g_lo = T.digits3[hi3] | (T.digits3[mid3] << u24) | (w << u48)  # digits 1-8
    g_hi = w >> u16  # digit 9
    # significant digits: up to the last one that is not '0'
    nd = (np.frexp((g_lo ^ T.zeros).astype(np.float64))[1] + 7) >> 3
    nd[g_hi != ord("0")] = 9
    t = ei * 10 + nd
    g_lo &= T.trunc_lo[t]
    g_hi &= T.trunc_hi[t]
    kept = g_lo & T.keep[t]
    moved = g_lo ^ kept  # the digits after the '.', one byte further
    h_lo = kept | (moved << u8) | T.dot_lo[t]
    h_hi = (g_hi << T.shift[t]) | (moved >> u56) | T.dot_hi[t]
    p = ei + (x < 0) * T.ne
    bits = T.prefix_bits[p]
    out[:, 0] = (h_lo << bits) | T.prefix[p]
    out[:, 1] = (h_hi << bits) | ((h_lo >> u1) >> T.prefix_carry[p])
    out[:, 1] |= (T.suffix[ei] ^ (newline << np.uint64(32))) << u24  # bytes 11-15
    return undone


def format_rows(table: np.ndarray) -> bytes:
    """The rows of a 2-D float table as CSV text: ``%.9g`` values, ',' between, '\\n' after.

    The same text as ``np.savetxt(buffer, table + 0.0, fmt="%.9g", delimiter=",")``.
    """
    table = np.asarray(table, dtype=np.float64)
    n, c = table.shape
    if n == 0 or c == 0:
        return b"" if c else b"\n" * n
    x = np.ascontiguousarray(table).ravel()
    per_block = max(1, _BLOCK // c) * c
    ends = np.zeros(c, dtype=np.uint64)
    ends[-1] = ord("\n") ^ ord(",")
    newline = np.tile(ends, per_block // c)
    out = np.empty((len(x), 2), dtype="<u8")
    undone = np.empty(len(x), dtype=bool)
    for lo in range(0, len(x), per_block):
        hi = min(len(x), lo + per_block)
        undone[lo:hi] = _format_block(x[lo:hi], newline[: hi - lo], out[lo:hi])
    raw = out.view(np.uint8).ravel()
    text = raw[raw != 0].tobytes()
    if undone.any():
        row_format = ",".join(["%.9g"] * c)
        lines = text.split(b"\n")
        with np.errstate(invalid="ignore"):  # a signalling NaN is written, not raised
            for i in np.flatnonzero(undone.reshape(n, c).any(axis=1)):
                lines[i] = (row_format % tuple((table[i] + 0.0).tolist())).encode("ascii")
        text = b"\n".join(lines)
    return text
