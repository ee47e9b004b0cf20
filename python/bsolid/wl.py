"""Wolfram Language list syntax in and out.

``loads`` reads the nested lists the paper's notebooks print: braces, integers,
rationals such as ``-3/2``, reals with ``*^`` exponents and precision marks
(``0.25``, ``0.25```, ``1.5`20.``), ``Sqrt[2]/2``, ``Pi``, sums, products and
parentheses, optionally as an assignment ``points = {...};``. ``dumps`` writes a
mesh as a ``Graphics3D[GraphicsComplex[points, Polygon[faces]]]`` expression.

Reading costs time linear in the length of the text: the nesting depth, the
size of exact numbers, the digits and exponents of literals and the number of
arithmetic operations per character are capped by the module constants below
(docs/limits.md), and anything beyond them, like anything that is not list
syntax, raises :class:`WLSyntaxError` naming the position in the text.

>>> from bsolid import wl
>>> wl.loads("{{-2,0},{-3/2,0},{-1,0}}")
[[-2, 0], [-1.5, 0], [-1, 0]]
>>> wl.loads("{0.25`, 1.5*^-3, Sqrt[2]/2}")
[0.25, 0.0015, 0.7071067811865476]
"""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np

__all__ = ["loads", "dumps", "WLSyntaxError", "MAX_DEPTH", "MAX_INT_BITS", "MAX_DIGITS", "MAX_DECIMAL_EXPONENT", "OPERATIONS_PER_CHAR"]

# Limits of ``loads``: each keeps the cost of reading polynomial (in fact
# linear) in the length of the text. Each is a module attribute that a caller
# may raise (``bsolid.wl.MAX_DEPTH = 200``); docs/limits.md lists them.

#: Deepest nesting read: every brace, parenthesis, bracket, sign and power
#: counts one level (``{{1}}`` is 2 levels, ``--1`` and ``2^2^2`` are 2).
MAX_DEPTH = 64
#: Exact numbers (integers and rationals) have at most this many bits in their
#: numerator and denominator; a power or product that would be larger is
#: refused before it is computed. float64 itself ends near 2^1024.
MAX_INT_BITS = 2048
#: A number literal has at most this many digits before its ``*^`` exponent.
MAX_DIGITS = 400
#: The ``*^`` exponent of a literal is at most this in magnitude.
MAX_DECIMAL_EXPONENT = 400
#: At most this many arithmetic operations per character of text (a scalar
#: times a list costs one per element), plus a fixed allowance of 4096.
OPERATIONS_PER_CHAR = 16


class WLSyntaxError(ValueError):
    """Text that is not Wolfram list syntax, or beyond one of the reader's
    limits: the message gives the position (0-based character offset)."""


_TOKEN = re.compile(
    r"""(?:
      (?P<num>(?:[0-9]+\.?[0-9]* | \.[0-9]+)(?:`[0-9]*\.?[0-9]*)?(?:\*\^[+-]?[0-9]+)?)
    | (?P<name>[A-Za-z$][A-Za-z0-9$]*)
    | (?P<op>[{}\[\](),+\-*/^;=])
    )""",
    re.VERBOSE | re.ASCII,
)
_SPACE = re.compile(r"\s*")
_COMMENT_MARK = re.compile(r"\(\*|\*\)")


def _tokens(text):
    """(kind, text, position) per token, in one pass over the text; comments
    ``(* ... *)`` (which nest) are skipped."""
    out = []
    n = len(text)
    pos = 0
    while True:
        pos = _SPACE.match(text, pos).end()
        if pos >= n:
            break
        if text.startswith("(*", pos):
            pos = _skip_comment(text, pos)
            continue
        m = _TOKEN.match(text, pos)
        if m is None:
            raise WLSyntaxError(f"unexpected character {text[pos]!r} at position {pos}")
        kind = m.lastgroup
        out.append((kind, m.group(kind), pos))
        pos = m.end()
    out.append(("end", "", n))
    return out


def _skip_comment(text, start):
    depth = 0
    for m in _COMMENT_MARK.finditer(text, start):
        depth += 1 if m.group() == "(*" else -1
        if depth == 0:
            return m.end()
    raise WLSyntaxError(f"unclosed comment at position {start}")


def _number(tok, pos):
    mant, _, exp = tok.partition("*^")
    mant, tick, _prec = mant.partition("`")
    digits = len(mant) - ("." in mant)
    if digits > MAX_DIGITS:
        raise WLSyntaxError(f"the number has more than {MAX_DIGITS} digits at position {pos} (the limit wl.MAX_DIGITS)")
    if len(exp.lstrip("+-")) > 12 or (exp and abs(int(exp)) > MAX_DECIMAL_EXPONENT):
        raise WLSyntaxError(
            f"the exponent *^{exp[:20]}{'...' if len(exp) > 20 else ''} is outside the range of float64 at position {pos} "
            f"(at most {MAX_DECIMAL_EXPONENT} in magnitude, the limit wl.MAX_DECIMAL_EXPONENT)"
        )
    e = int(exp) if exp else 0
    if "." not in mant and not tick:
        return _exact(Fraction(int(mant)) * Fraction(10) ** e, pos)
    x = float(f"{mant}e{e}")  # one correctly rounded decimal conversion
    if not math.isfinite(x):
        raise WLSyntaxError(f"the number {tok} is outside the range of float64 at position {pos}")
    return x


def _exact(v, pos):
    """An exact number, checked against MAX_INT_BITS."""
    if v.numerator.bit_length() > MAX_INT_BITS or v.denominator.bit_length() > MAX_INT_BITS:
        raise WLSyntaxError(f"the exact number has more than the limit of {MAX_INT_BITS} bits at position {pos} (wl.MAX_INT_BITS)")
    return v


def _real(x, pos):
    if isinstance(x, complex):
        raise WLSyntaxError(f"the result is not a real number at position {pos}")
    if not math.isfinite(x):
        raise WLSyntaxError(f"the number overflows float64 at position {pos}")
    return x


def _checked(v, pos):
    return _exact(v, pos) if isinstance(v, Fraction) else _real(v, pos)


def _power(a, b, pos):
    """``a ^ b``: exact for an exact base and an integer exponent (refused
    before it is computed when the result would exceed MAX_INT_BITS), else float64."""
    if isinstance(a, Fraction) and isinstance(b, Fraction) and b.denominator == 1:
        e = b.numerator
        if e == 0:
            return Fraction(1)
        if a == 0:
            if e < 0:
                raise ZeroDivisionError
            return a
        if abs(a) == 1:  # 1 and -1 to any power, without computing it
            return a if e % 2 else Fraction(1)
        bits = abs(e) * max(math.log2(abs(a.numerator)), math.log2(a.denominator))
        if bits > MAX_INT_BITS:
            raise WLSyntaxError(
                f"the power would be an exact number of about {min(bits, 1e18):.0f} bits, "
                f"more than the limit of {MAX_INT_BITS} bits (wl.MAX_INT_BITS), at position {pos}"
            )
        return a**e
    x, y = float(a), float(b)
    if x < 0 and not y.is_integer():
        raise WLSyntaxError(f"the power of a negative number is not a real number at position {pos}")
    return x**y


def _scalar(a, b, op, pos):
    """One arithmetic operation on two numbers; every failure is a WLSyntaxError at ``pos``."""
    try:
        if op == "+":
            r = a + b
        elif op == "-":
            r = a - b
        elif op == "*":
            r = a * b
        elif op == "/":
            r = a / b
        else:
            r = _power(a, b, pos)
    except ZeroDivisionError:
        raise WLSyntaxError(f"division by zero at position {pos}") from None
    except OverflowError:
        raise WLSyntaxError(f"the result of {op!r} overflows float64 at position {pos}") from None
    if isinstance(r, Fraction):
        if r.numerator.bit_length() > MAX_INT_BITS or r.denominator.bit_length() > MAX_INT_BITS:
            raise WLSyntaxError(f"the result of {op!r} would be an exact number of more than the limit of {MAX_INT_BITS} bits (wl.MAX_INT_BITS), at position {pos}")
        return r
    if isinstance(r, complex):
        raise WLSyntaxError(f"the result of {op!r} is not a real number at position {pos}")
    if not math.isfinite(r):
        raise WLSyntaxError(f"the result of {op!r} overflows float64 at position {pos}")
    return r


class _Parser:
    """Recursive descent over the token list: expr = term (+|- term)*,
    term = factor (*|/ factor)*, factor = (+|-) factor | primary (^ factor)?."""

    def __init__(self, text):
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0
        self.n = len(text)
        self.budget = OPERATIONS_PER_CHAR * len(text) + 4096
        self.limit = self.budget

    def peek(self):
        return self.toks[self.i]

    def take(self, value=None):
        t = self.toks[self.i]
        if value is not None and t[1] != value:
            raise WLSyntaxError(f"expected {value!r} at position {t[2]}, got {t[1] or 'the end'!r}")
        self.i += 1
        return t

    def enter(self, pos):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise WLSyntaxError(
                f"nested more than {MAX_DEPTH} levels deep at position {pos} "
                "(braces, parentheses, brackets, signs and powers count; the limit wl.MAX_DEPTH)"
            )

    def charge(self, pos):
        self.budget -= 1
        if self.budget < 0:
            raise WLSyntaxError(
                f"more than {self.limit} arithmetic operations for a text of {self.n} characters "
                f"at position {pos} (wl.OPERATIONS_PER_CHAR per character)"
            )

    def top(self):
        # an optional assignment: name = expr;
        if self.peek()[0] == "name" and self.toks[self.i + 1][1] == "=":
            self.i += 2
        v = self.expr()
        if self.peek()[1] == ";":
            self.take(";")
        if self.peek()[0] != "end":
            t = self.peek()
            raise WLSyntaxError(f"unexpected {t[1]!r} at position {t[2]}")
        return v

    def expr(self):
        v = self.term()
        while self.peek()[0] == "op" and self.peek()[1] in ("+", "-"):
            _, op, pos = self.take()
            v = self.arith(v, self.term(), op, pos)
        return v

    def term(self):
        v = self.factor()
        while self.peek()[0] == "op" and self.peek()[1] in ("*", "/"):
            _, op, pos = self.take()
            v = self.arith(v, self.factor(), op, pos)
        return v

    def factor(self):
        kind, val, pos = self.peek()
        if kind == "op" and val in ("-", "+"):
            self.take()
            self.enter(pos)
            v = self.factor()
            self.depth -= 1
            return self.neg(v, pos) if val == "-" else v
        v = self.primary()
        if self.peek()[1] == "^":
            pos = self.take()[2]
            self.enter(pos)
            v = self.arith(v, self.factor(), "^", pos)
            self.depth -= 1
        return v

    def primary(self):
        kind, val, pos = self.take()
        if kind == "num":
            return _number(val, pos)
        if val == "{":
            self.enter(pos)
            items = []
            if self.peek()[1] != "}":
                items.append(self.element())
                while self.peek()[1] == ",":
                    self.take(",")
                    items.append(self.element())
            self.take("}")
            self.depth -= 1
            return items
        if val == "(":
            self.enter(pos)
            v = self.expr()
            self.take(")")
            self.depth -= 1
            return v
        if kind == "name":
            if val == "Pi":
                return math.pi
            if val == "E":
                return math.e
            if val in ("Sqrt", "N"):
                self.enter(self.take("[")[2])
                v = self.expr()
                self.take("]")
                self.depth -= 1
                return self.apply(val, v, pos)
            raise WLSyntaxError(f"unknown symbol {val!r} at position {pos} (numbers, lists, Sqrt, Pi and arithmetic are understood)")
        raise WLSyntaxError(f"unexpected {val or 'end of text'!r} at position {pos}")

    def element(self):
        """One list element; an exact number must fit in float64 (checked here,
        where its position is known)."""
        pos = self.peek()[2]
        v = self.expr()
        if isinstance(v, Fraction):
            try:
                ok = math.isfinite(float(v))
            except OverflowError:
                ok = False
            if not ok:
                raise WLSyntaxError(f"the exact number is outside the range of float64 at position {pos}")
        return v

    # ----- arithmetic, elementwise over lists (each element costs one operation)
    def apply(self, name, v, pos):
        if isinstance(v, list):
            return [self.apply(name, x, pos) for x in v]
        self.charge(pos)
        if name == "Sqrt" and v < 0:
            raise WLSyntaxError(f"Sqrt of a negative number {float(v)} is not real at position {pos}")
        if name == "Sqrt" and isinstance(v, Fraction):
            r = math.isqrt(v.numerator), math.isqrt(v.denominator)
            if r[0] ** 2 == v.numerator and r[1] ** 2 == v.denominator:
                return Fraction(r[0], r[1])
        try:
            x = float(v)
        except OverflowError:
            raise WLSyntaxError(f"the argument of {name} overflows float64 at position {pos}") from None
        return math.sqrt(x) if name == "Sqrt" else x

    def neg(self, v, pos):
        if isinstance(v, list):
            return [self.neg(x, pos) for x in v]
        self.charge(pos)
        return -v

    def arith(self, a, b, op, pos):
        if isinstance(a, list) or isinstance(b, list):
            if isinstance(a, list) and isinstance(b, list):
                if len(a) != len(b):
                    raise WLSyntaxError(f"lists of lengths {len(a)} and {len(b)} cannot be combined with {op!r} at position {pos}")
                return [self.arith(x, y, op, pos) for x, y in zip(a, b)]
            if isinstance(a, list):
                return [self.arith(x, b, op, pos) for x in a]
            return [self.arith(a, y, op, pos) for y in b]
        self.charge(pos)
        return _scalar(a, b, op, pos)


class _Place(Exception):
    """An element out of float64's range, with its index path (internal)."""

    def __init__(self, message):
        super().__init__(message)
        self.path = []


def _plain(v):
    if isinstance(v, list):
        out = []
        for i, x in enumerate(v):
            try:
                out.append(_plain(x))
            except _Place as p:
                p.path.insert(0, i)
                raise
        return out
    if isinstance(v, Fraction):
        try:
            x = float(v)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            size = math.log10(abs(v.numerator)) - math.log10(v.denominator)
            raise _Place(f"is an exact number outside the range of float64 (about 10^{size:.0f})")
        return int(v.numerator) if v.denominator == 1 else x
    return float(v)


def loads(text: str):
    """Parse Wolfram Language list text into nested Python lists of numbers.

    Integers stay ``int``; rationals and reals become ``float``. The work is
    linear in the length of the text.

    Raises
    ------
    TypeError
        ``text`` is not a string.
    WLSyntaxError
        (a ``ValueError``) Text that is not list syntax, or beyond one of the
        limits ``MAX_DEPTH``, ``MAX_INT_BITS``, ``MAX_DIGITS``,
        ``MAX_DECIMAL_EXPONENT``, ``OPERATIONS_PER_CHAR`` (module attributes,
        see docs/limits.md); the message names the position in the text.
        Nothing else is raised, except ``MemoryError`` when the result itself
        does not fit in memory.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a string, got {type(text).__name__}")
    parser = _Parser(text)
    try:
        value = parser.top()
    except RecursionError:
        # only when MAX_DEPTH was raised beyond what Python's stack allows
        pos = parser.toks[min(parser.i, len(parser.toks) - 1)][2]
        raise WLSyntaxError(f"nested too deeply for Python at position {pos} (lower wl.MAX_DEPTH, now {MAX_DEPTH})") from None
    try:
        return _plain(value)
    except _Place as p:
        raise WLSyntaxError(f"the element {''.join(f'[{i}]' for i in p.path)} {p}") from None
    except RecursionError:
        raise WLSyntaxError(f"nested too deeply for Python (lower wl.MAX_DEPTH, now {MAX_DEPTH})") from None


def _fmt(x: float) -> str:
    if float(x).is_integer() and abs(x) < 1e15:
        return f"{int(x)}."
    r = repr(float(x))
    if "e" in r:
        m, e = r.split("e")
        return f"{m}*^{int(e)}"
    return r


def dumps(obj, plot_points=None) -> str:
    """A ``Graphics3D[GraphicsComplex[points, Polygon[faces]]]`` expression of a
    mesh (the boundary of a ``HexMesh``, the quads of a ``QuadMesh``) or of a
    spline's mesh; faces are 1-based, as Mathematica counts."""
    from .mesh import HexMesh, QuadMesh
    from .splines import BSplineSolid, BSplineSurface

    if isinstance(obj, (BSplineSolid, BSplineSurface)):
        obj = obj.mesh(plot_points)
    if isinstance(obj, HexMesh):
        quads, tris = obj.boundary_faces()
        faces = [list(map(int, f)) for f in quads] + [list(map(int, f)) for f in tris]
    elif isinstance(obj, QuadMesh):
        faces = [list(dict.fromkeys(map(int, f))) for f in obj.cells]
        faces = [f for f in faces if len(f) >= 3]
    else:
        raise TypeError(f"dumps needs a mesh, a surface or a solid, got {type(obj).__name__}")
    pts = np.asarray(obj.points, dtype=float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    ptxt = ",".join("{" + ",".join(_fmt(c) for c in p) + "}" for p in pts)
    ftxt = ",".join("{" + ",".join(str(i + 1) for i in f) + "}" for f in faces)
    return f"Graphics3D[GraphicsComplex[{{{ptxt}}}, Polygon[{{{ftxt}}}]]]"
