"""Numeric text tables (TUM, EuRoC, KITTI): every line validated, stamps exact, memory bounded.

One parser for the plain-text formats: a file of lines of numbers separated by whitespace or
commas, ``#`` comments, an optional header line.  Every data line is checked against the
grammar of a decimal number (a malformed number such as ``1.5_0``, ``1.-5`` or ``+-5`` is refused
with its line number, never read as a prefix), every line must have the same number of
columns, a line may not be longer than :data:`MAX_LINE` bytes (so one huge number costs
nothing), and stamps are converted from their decimal text to exact integer nanoseconds
whatever the notation (exponents included), refused when out of the int64 range.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, Decimal, localcontext

import numpy as np

from rotframes.errors import FileFormatError

#: Longest line accepted, bytes (a TUM line is ~100, a EuRoC ground-truth line ~350).
MAX_LINE = 4096
#: Longest stamp accepted, characters.
MAX_STAMP = 48
#: Largest |stamp| in ns: int64.
NS_MAX = 2**63 - 1
#: A decimal number as the formats write it (no ``_``, one sign, one point, digits required).
NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
#: Values (not stamps) may also be ``nan`` / ``inf`` (the mapping refuses them by name).
VALUE = rf"(?:{NUMBER}|[+-]?(?i:nan|inf|infinity))"
_NUMBER_RE = re.compile(NUMBER)
_VALUE_RE = re.compile(VALUE)
_COMMENT = re.compile(r"#[^\n]*")
_FIRST = re.compile(r"^[ \t]*([^ \t,\r\n]+)", re.M)
_SPACE = b" \t\r\n\f\v"
_SOLID = np.ones(256, dtype=bool)
_SOLID[np.frombuffer(_SPACE, np.uint8)] = False
_TEXT_CONTROL = np.zeros(256, dtype=bool)
_TEXT_CONTROL[[9, 10, 13]] = True


@dataclass(frozen=True)
class Table:
    """The data lines of a numeric text file.

    Attributes
    ----------
    names : column names from the header line, or None without one.
    t_ns : (N,) int64 stamps of the first column (exact ns), or None when ``stamp=None``.
    values : (N, K) float64, the other columns (all columns when ``stamp=None``).
    lines : (N,) int64, the 1-based line number of each row in the file.
    """

    names: list[str] | None
    t_ns: np.ndarray | None
    values: np.ndarray
    lines: np.ndarray


def _line_of(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _bad_line(path: str, what: str, number: int, line: str, cols: int, sep: str,
              first: str) -> FileFormatError:
    """The one-line error for data line ``number`` (1-based), naming what is wrong."""
    cells = [c for c in re.split(sep, line.strip()) if c != ""]
    for k, c in enumerate(cells):
        pat = _NUMBER_RE if (k == 0 and first == "stamp") else _VALUE_RE
        if not pat.fullmatch(c):
            shown = c if len(c) <= 40 else c[:20] + "..." + c[-10:]
            return FileFormatError(f"{path}: line {number}: {shown!r} is not a number "
                                   f"(a {what})")
    return FileFormatError(f"{path}: line {number}: {len(cells)} columns, expected {cols} "
                           f"(a {what})")


def stamps_to_ns(tokens: list[str], scale: int, path: str = "", lines: np.ndarray | None = None
                 ) -> np.ndarray:
    """Decimal stamps to exact integer nanoseconds, whatever the notation.

    Parameters
    ----------
    tokens : list of str, length N
        Stamps matching :data:`NUMBER` (``1305031102.175304``, ``1.305031102175304e9``).
    scale : int
        The stamps' unit in powers of ten of a ns: 9 for seconds, 0 for nanoseconds.
    path : str, optional
        The file, for messages.
    lines : (N,) int64, optional
        The line of each stamp, for messages.

    Returns
    -------
    (N,) int64
        round(stamp · 10**scale) ns, half to even, computed on the decimal digits (never
        through a float).

    Raises
    ------
    FileFormatError
        A stamp out of the int64 ns range (|t| ≥ 9.22e9 s for seconds).

    Notes
    -----
    The common notation (no exponent, at most ``scale`` decimals and few enough integer digits
    that int64 cannot overflow) is converted in bulk with numpy; any other stamp (an exponent,
    more decimals, very many digits) exactly with :class:`decimal.Decimal`, one by one.
    """
    n = len(tokens)
    out = np.zeros(n, dtype=np.int64)
    if n == 0:
        return out
    arr = np.array(tokens, dtype="S")
    neg = np.char.startswith(arr, b"-")
    body = np.char.lstrip(arr, b"+-")
    parts = np.char.partition(body, b".")
    whole, frac = parts[:, 0], parts[:, 2]
    max_whole = 18 - scale if scale < 9 else 10
    plain = ((np.char.find(np.char.lower(body), b"e") < 0)
             & (np.char.str_len(frac) <= scale) & (np.char.str_len(whole) <= max_whole))
    idx = np.flatnonzero(plain)
    if idx.size:
        w = np.where(np.char.str_len(whole[idx]) == 0, b"0", whole[idx]).astype(np.int64)
        # the largest whole part with no overflow of w * 10**scale + fraction
        limit = NS_MAX // 10**scale - 1
        big = w > limit
        if scale:
            f = np.char.ljust(frac[idx], scale, b"0")
            f = np.where(np.char.str_len(f) == 0, b"0", f).astype(np.int64)
        else:
            f = np.zeros(idx.size, np.int64)
        ns = np.where(big, 0, w) * 10**scale + f
        out[idx] = np.where(neg[idx], -ns, ns)
        plain[idx[big]] = False  # checked exactly below
    with localcontext() as ctx:  # exact: more digits than any accepted stamp has
        ctx.prec = 2 * MAX_STAMP
        for i in np.flatnonzero(~plain).tolist():
            d = Decimal(tokens[i])
            if d and d.adjusted() + scale > 19:
                raise _range(path, lines, i, tokens[i], scale)
            v = int(d.scaleb(scale).to_integral_value(ROUND_HALF_EVEN))
            if abs(v) > NS_MAX:
                raise _range(path, lines, i, tokens[i], scale)
            out[i] = v
    return out


def _range(path: str, lines: np.ndarray | None, i: int, token: str,
           scale: int) -> FileFormatError:
    where = f"line {int(lines[i])}: " if lines is not None else ""
    unit = "s" if scale == 9 else "ns" if scale == 0 else f"1e-{scale} s"
    limit = f"{NS_MAX * 10.0**-scale:.4g} {unit}"
    return FileFormatError(f"{path}: {where}stamp {token} out of range (|t| must be below "
                           f"{limit}, int64 ns)")


def read_table(path: str | os.PathLike[str], what: str, *, columns: int | None = None,
               comma: bool = False, stamp: str | None = "s", header: bool = False
               ) -> Table:
    """Read a numeric text table, every line validated.

    Parameters
    ----------
    path : str or os.PathLike
        The file (a regular file; a FIFO or a device is refused before it is opened).
    what : str
        What the file is (``"TUM trajectory"``), for messages.
    columns : int, optional
        Columns every data line must have; default: those of the header, else of the first
        data line.
    comma : bool, optional
        Columns separated by commas (optional spaces around), else by whitespace.
    stamp : {"s", "ns", None}, optional
        The first column is a stamp in seconds or in nanoseconds (converted exactly to int64
        ns), or there is no stamp column.
    header : bool, optional
        The first non-comment line is a header of names if its first cell is not a number
        (a EuRoC ``#timestamp [ns],...`` line counts as a header, not a comment).

    Returns
    -------
    Table
        Names, stamps, values and the line number of every row.

    Raises
    ------
    FileFormatError
        Not readable, not text, a line longer than :data:`MAX_LINE` bytes, a malformed
        number, another number of columns, a stamp out of range or no data line: one line
        naming the file and the line.
    """
    path = os.fspath(path)
    data = read_regular(path)
    buf = np.frombuffer(data, dtype=np.uint8)
    nl = np.flatnonzero(buf == 10)
    ends = np.append(nl, buf.size)
    starts = np.concatenate([[0], nl + 1])
    long = np.flatnonzero(ends - starts > MAX_LINE)
    if long.size:
        raise FileFormatError(f"{path}: line {int(long[0]) + 1}: longer than {MAX_LINE} "
                              f"bytes (not a {what})")
    # bytes that are no text of these formats: non-ASCII, and control bytes but tab, LF, CR
    # (a form feed would pass for a blank to one parser and for a cell to another)
    high = np.flatnonzero((buf >= 127) | ((buf < 32) & ~_TEXT_CONTROL[buf]))
    if high.size:
        pos = int(high[0])
        raise FileFormatError(f"{path}: line {int(np.searchsorted(nl, pos)) + 1}: not text "
                              f"(byte 0x{buf[pos]:02x}; not a {what})")
    text = data.decode("ascii")
    names: list[str] | None = None
    if header:
        m = re.search(r"^[ \t]*([^\s].*)$", text, re.M)
        if m is not None:
            cells = [c.strip() for c in m.group(1).split(",")]
            if not _NUMBER_RE.fullmatch(cells[0]):
                names = [re.sub(r"\[.*?\]", "", c).strip().lstrip("#").strip() for c in cells]
                text = text[:m.start()] + " " * (m.end() - m.start()) + text[m.end():]
    text = _COMMENT.sub("", text)
    sep = r"[ \t]*,[ \t]*" if comma else r"[ \t]+"
    first = "stamp" if stamp is not None else "value"
    if columns is None:
        if names is not None:
            columns = len(names)
        else:
            m = re.search(r"^[ \t]*(\S.*?)[ \t\r]*$", text, re.M)
            if m is None:
                raise FileFormatError(f"{path}: {what} with no samples")
            columns = len([c for c in re.split(sep, m.group(1)) if c])
    head = NUMBER if stamp is not None else VALUE
    row = re.compile(rf"^[ \t]*{head}(?:{sep}{VALUE}){{{columns - 1}}}[ \t\r]*$", re.M)
    rest = row.sub("", text)
    bad = re.search(r"\S", rest)
    if bad is not None:
        number = _line_of(rest, bad.start())
        raise _bad_line(path, what, number, text.split("\n")[number - 1], columns, sep, first)
    # the data lines: those with a non-space byte (comments are blanked, the header too)
    tb = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    solid = _SOLID[tb]  # one byte a byte: no int64 temporaries of the file's size
    first_byte = np.concatenate([[0], np.flatnonzero(tb == 10) + 1])
    first_byte = first_byte[first_byte < tb.size]
    per_line = np.logical_or.reduceat(solid, first_byte) if tb.size else np.zeros(0, bool)
    del solid
    lines = np.flatnonzero(per_line) + 1
    if lines.size == 0:
        raise FileFormatError(f"{path}: {what} with no samples")
    flat = text.replace(",", " ") if comma else text
    values = _floats(flat, lines.size * columns, path, what)
    values = values.reshape(lines.size, columns)
    t_ns = None
    if stamp is not None:
        tokens = _FIRST.findall(text)
        if len(tokens) != lines.size:  # pragma: no cover - the grammar above makes it so
            raise FileFormatError(f"{path}: {what}: cannot read the stamps")
        long_stamp = [i for i, s in enumerate(tokens) if len(s) > MAX_STAMP]
        if long_stamp:
            raise FileFormatError(f"{path}: line {int(lines[long_stamp[0]])}: stamp of more "
                                  f"than {MAX_STAMP} characters")
        t_ns = stamps_to_ns(tokens, 9 if stamp == "s" else 0, path, lines)
        values = values[:, 1:]
    return Table(names, t_ns, np.ascontiguousarray(values), lines.astype(np.int64))


def _floats(text: str, count: int, path: str, what: str) -> np.ndarray:
    """The ``count`` whitespace-separated numbers of validated ``text`` as float64."""
    if count == 0:
        return np.zeros(0)
    vals = np.fromstring(text, dtype=np.float64, sep=" ")
    if vals.size != count:  # pragma: no cover - the grammar above makes it so
        raise FileFormatError(f"{path}: {what}: read {vals.size} numbers, expected {count}")
    return vals


def read_regular(path: str) -> bytes:
    """The bytes of the regular file ``path``; a FIFO, device or socket is refused at once.

    Parameters
    ----------
    path : str
        The file.

    Returns
    -------
    bytes

    Raises
    ------
    FileFormatError
        Not a regular file, or not readable.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise FileFormatError(f"{path}: {exc.strerror or exc}") from None
    try:
        import stat

        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise FileFormatError(f"{path}: not a regular file (a pipe, device or socket "
                                  "is not read)")
        with os.fdopen(fd, "rb", closefd=False) as f:
            return f.read()
    except OSError as exc:
        raise FileFormatError(f"{path}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


__all__ = ["MAX_LINE", "NUMBER", "Table", "read_regular", "read_table", "stamps_to_ns"]
