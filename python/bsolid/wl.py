"""Wolfram Language list syntax in and out.

``loads`` reads the nested lists the paper's notebooks print: braces, integers,
rationals such as ``-3/2``, reals with ``*^`` exponents and precision marks
(``0.25``, ``0.25```, ``1.5`20.``), ``Sqrt[2]/2``, ``Pi``, sums, products and
parentheses, optionally as an assignment ``points = {...};``. ``dumps`` writes a
mesh as a ``Graphics3D[GraphicsComplex[points, Polygon[faces]]]`` expression.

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

__all__ = ["loads", "dumps", "WLSyntaxError"]

MAX_DEPTH = 64


class WLSyntaxError(ValueError):
    """Text that is not Wolfram list syntax: the message gives the position."""


_TOKEN = re.compile(
    r"""\s*(?:
      (?P<num>\d+\.?\d*(?:`\d*\.?\d*)?(?:\*\^[+-]?\d+)? | \.\d+(?:`\d*\.?\d*)?(?:\*\^[+-]?\d+)?)
    | (?P<name>[A-Za-z$][A-Za-z0-9$]*)
    | (?P<op>[{}\[\](),+\-*/^;=])
    )""",
    re.VERBOSE,
)


def _tokens(text):
    pos = 0
    out = []
    text = re.sub(r"\(\*.*?\*\)", " ", text, flags=re.S)  # comments
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise WLSyntaxError(f"unexpected character {text[pos:pos + 1]!r} at position {pos}")
        kind = m.lastgroup
        out.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    out.append(("end", "", len(text)))
    return out


def _number(tok):
    mant, _, exp = tok.partition("*^")
    mant, tick, _prec = mant.partition("`")
    is_real = "." in mant or tick
    e = int(exp) if exp else 0
    if abs(e) > 400 or len(mant) > 400:
        raise WLSyntaxError(f"the number {tok} is outside the range of float64")
    if not is_real:
        return Fraction(int(mant)) * Fraction(10) ** e
    return float(f"{mant}e{e}")  # one correctly rounded decimal conversion


class _Parser:
    def __init__(self, text):
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0

    def peek(self):
        return self.toks[self.i]

    def take(self, value=None):
        t = self.toks[self.i]
        if value is not None and t[1] != value:
            raise WLSyntaxError(f"expected {value!r} at position {t[2]}, got {t[1] or 'the end'!r}")
        self.i += 1
        return t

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
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise WLSyntaxError(f"nested more than {MAX_DEPTH} levels deep")
        v = self.term()
        while self.peek()[1] in "+-" and self.peek()[0] == "op":
            op = self.take()[1]
            w = self.term()
            v = _arith(v, w, op)
        self.depth -= 1
        return v

    def term(self):
        v = self.factor()
        while self.peek()[1] in ("*", "/") and self.peek()[0] == "op":
            op = self.take()[1]
            v = _arith(v, self.factor(), op)
        return v

    def factor(self):
        t = self.peek()
        if t[1] in ("-", "+") and t[0] == "op":
            self.take()
            v = self.factor()
            return _neg(v) if t[1] == "-" else v
        v = self.primary()
        if self.peek()[1] == "^":
            self.take()
            v = _arith(v, self.factor(), "^")
        return v

    def primary(self):
        kind, val, pos = self.take()
        if kind == "num":
            return _number(val)
        if val == "{":
            items = []
            if self.peek()[1] != "}":
                items.append(self.expr())
                while self.peek()[1] == ",":
                    self.take(",")
                    items.append(self.expr())
            self.take("}")
            return items
        if val == "(":
            v = self.expr()
            self.take(")")
            return v
        if kind == "name":
            if val == "Pi":
                return math.pi
            if val == "E":
                return math.e
            if val in ("Sqrt", "N"):
                self.take("[")
                v = self.expr()
                self.take("]")
                return _apply(math.sqrt if val == "Sqrt" else float, v, val)
            raise WLSyntaxError(f"unknown symbol {val!r} at position {pos} (numbers, lists, Sqrt, Pi and arithmetic are understood)")
        raise WLSyntaxError(f"unexpected {val or 'end of text'!r} at position {pos}")


def _apply(f, v, name):
    if isinstance(v, list):
        return [_apply(f, x, name) for x in v]
    if f is math.sqrt and v < 0:
        raise WLSyntaxError(f"Sqrt of a negative number {float(v)} is not real")
    if f is math.sqrt and isinstance(v, Fraction):
        r = math.isqrt(v.numerator), math.isqrt(v.denominator)
        if r[0] ** 2 == v.numerator and r[1] ** 2 == v.denominator:
            return Fraction(r[0], r[1])
    return f(float(v))


def _neg(v):
    return [_neg(x) for x in v] if isinstance(v, list) else -v


def _arith(a, b, op):
    if isinstance(a, list) or isinstance(b, list):
        if isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                raise WLSyntaxError(f"lists of lengths {len(a)} and {len(b)} cannot be combined with {op!r}")
            return [_arith(x, y, op) for x, y in zip(a, b)]
        return [_arith(x, b, op) for x in a] if isinstance(a, list) else [_arith(a, y, op) for y in b]
    try:
        if op == "+":
            return a + b
        if op == "-":
            return a - b
        if op == "*":
            return a * b
        if op == "/":
            return a / b
        if isinstance(a, Fraction) and isinstance(b, Fraction) and b.denominator == 1 and abs(b) < 4096:
            return a ** int(b)
        return float(a) ** float(b)
    except ZeroDivisionError:
        raise WLSyntaxError("division by zero") from None


def _plain(v):
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, Fraction):
        if v.denominator == 1:
            return int(v.numerator)
        return float(v)
    x = float(v)
    if not math.isfinite(x):
        raise WLSyntaxError(f"the number {x} is not finite")
    return x


def loads(text: str):
    """Parse Wolfram Language list text into nested Python lists of numbers
    (integers stay ``int``, rationals and reals become ``float``)."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a string, got {type(text).__name__}")
    return _plain(_Parser(text).top())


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
