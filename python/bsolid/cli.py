"""The ``bsolid`` command line (``bsolid --help``, ``bsolid COMMAND --help``).

Commands: ``info FILE``, ``render FILE -o OUT``, ``export FILE -o OUT``,
``convert IN OUT``, ``paper --out DIR``, ``examples --out DIR``, ``demo``.
Bad input or a bad file: a one-line message on stderr and exit code 2, no
traceback. Long work shows a progress bar on a terminal, nothing in a pipe.
"""

from __future__ import annotations

import argparse
import os
import sys

__all__ = ["main"]


class UsageError(ValueError):
    """A user mistake on the command line."""


class _Progress:
    """A progress bar on a terminal, silence in a pipe."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def __call__(self, done, total, what):
        if not self.tty:
            return
        width = 30
        filled = int(width * done / max(total, 1))
        self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {what:<12}")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


def _read(path, index=None):
    from . import io

    items = io.read_any(path)
    if index is not None:
        if not 0 <= index < len(items):
            raise UsageError(f"--item {index} is out of range: {path} holds {len(items)} spline(s)")
        return [items[index]]
    return items


def _triple(text, name, kind=float):
    try:
        vals = [kind(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise UsageError(f"{name} must be numbers separated by commas, got {text!r}") from None
    return vals


def _cmd_info(args):
    import numpy as np

    from .splines import BSplineSolid

    for k, s in enumerate(_read(args.file)):
        print(f"[{k}] {s!r}")
        nd = s._NDIR
        degs = [s.degree] if nd == 1 else s.degree
        kn = [s.knots] if nd == 1 else s.knots
        for d in range(nd):
            print(f"    {'uvw'[d]}: degree {degs[d]}, {len(kn[d])} knots {np.array2string(np.asarray(kn[d]), precision=4, max_line_width=200, threshold=12)}")
        if isinstance(s, BSplineSolid) and s.dim == 3:
            rep = s.validity_report()
            print(f"    volume {s.volume():.12g}, centroid {np.array2string(s.centroid(), precision=6)}")
            print(f"    {str(rep).splitlines()[0]}")
    return 0


def _style(args):
    style = {}
    if args.color:
        style["color"] = args.color
    if args.opacity is not None:
        if not 0 <= args.opacity <= 1:
            raise UsageError(f"--opacity must be in [0, 1], got {args.opacity}")
        style["opacity"] = args.opacity
    return style


def _cmd_render(args):
    from . import plot

    items = _read(args.file, args.item)
    vp = _triple(args.view_point, "--view-point")
    if len(vp) != 3:
        raise UsageError(f"--view-point needs 3 numbers, got {len(vp)}")
    size = _triple(args.size, "--size", int)
    if len(size) != 2:
        raise UsageError(f"--size needs 2 numbers (width, height), got {len(size)}")
    pp = None if args.plot_points is None else _triple(args.plot_points, "--plot-points", int)
    scene = plot.Scene(view_point=vp, boxed=args.boxed, axes=args.axes, image_size=size)
    for s in items:
        if args.lattice:
            scene.add(plot.Lattice(s))
        scene.add(s, plot_points=None if pp is None else (pp[0] if len(pp) == 1 else pp), cells=args.cells, **_style(args))
    scene.save(args.output)
    print(f"wrote {args.output}")
    return 0


def _cmd_export(args):
    from . import io

    items = _read(args.file, args.item if args.item is not None else 0)
    pp = None if args.plot_points is None else _triple(args.plot_points, "--plot-points", int)
    io.export_mesh(items[0], args.output, plot_points=None if pp is None else (pp[0] if len(pp) == 1 else pp))
    print(f"wrote {args.output}")
    return 0


def _cmd_convert(args):
    from . import io, wl
    from ._files import atomic_write

    items = _read(args.input)
    to = args.to
    if to is None:
        ext = os.path.splitext(args.output)[1].lower()
        to = {".json": "bsolid", ".wl": "wl", ".m": "wl"}.get(ext)
        if to is None:
            raise UsageError(f"cannot tell the target format of {args.output!r}: give --to bsolid|geomdl|splinepy|wl")
    if to == "bsolid":
        io.save(args.output, items)
    elif to == "geomdl":
        io.write_geomdl(args.output, items)
    elif to == "splinepy":
        io.write_splinepy(args.output, items)
    elif to == "wl":
        if len(items) != 1:
            raise UsageError("Wolfram text holds one mesh: give a file with one spline")
        atomic_write(args.output, (wl.dumps(items[0]) + "\n").encode())
    print(f"wrote {args.output} ({to})")
    return 0


def _cmd_paper(args):
    from . import paper

    files = paper.figures(args.out, fmt=args.format, progress=_Progress())
    print(f"wrote {len(files) - 1} figures and {files[-1]}")
    return 0


def _cmd_examples(args):
    from . import io, paper, shapes

    os.makedirs(args.out, exist_ok=True)
    models = {
        "curve_2d": paper.curve_2d(), "curve_3d": paper.curve_3d(), "random_surface": paper.random_surface(),
        "ring_surface": paper.ring_surface(), "ring_solid": paper.ring_solid(), "first_example": paper.first_example(),
        "nurbs_example": paper.nurbs_example(), "hollow_cylinder": paper.hollow_cylinder_step(4),
        "torus": shapes.torus(), "helix": shapes.helix(tolerance=1e-4)[0],
    }
    bar = _Progress()
    for k, (name, s) in enumerate(models.items()):
        bar(k, len(models), name)
        io.save(os.path.join(args.out, f"{name}.json"), s, name=name, metadata={"source": "Ipanaque, Velezmoro, Urbina: Bspline solids manipulation with Mathematica"})
    bar(len(models), len(models), "done")
    print(f"wrote {len(models)} models to {args.out}")
    return 0


def _cmd_demo(args):
    from . import paper

    return paper.main()


def _parser():
    p = argparse.ArgumentParser(prog="bsolid", description="B-spline and NURBS solids: information, pictures, meshes, conversions and the paper's examples.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    i = sub.add_parser("info", help="kind, degrees, knots, domain, volume and validity of the splines in FILE")
    i.add_argument("file", help="a bsolid, geomdl or splinepy JSON file, or Wolfram text (.wl, .m)")
    i.set_defaults(func=_cmd_info)
    r = sub.add_parser("render", help="draw FILE to a PNG, SVG or PDF")
    r.add_argument("file")
    r.add_argument("-o", "--output", required=True, help="OUT.png, OUT.svg or OUT.pdf")
    r.add_argument("--item", type=int, help="draw only this spline of a model (from 0)")
    r.add_argument("--plot-points", help="samples per direction: one count or u,v,w")
    r.add_argument("--view-point", default="1.3,-2.4,2", help="Mathematica's ViewPoint (default 1.3,-2.4,2)")
    r.add_argument("--lattice", action="store_true", help="draw the control lattice (the paper's Meshing)")
    r.add_argument("--cells", action="store_true", help="draw every cell, as MakePolyhedrons does")
    r.add_argument("--color", help="face colour (a matplotlib colour name or #rrggbb)")
    r.add_argument("--opacity", type=float, help="face opacity in [0, 1]")
    r.add_argument("--boxed", action=argparse.BooleanOptionalAction, default=True, help="draw the bounding box (Boxed)")
    r.add_argument("--axes", action="store_true", help="draw axes")
    r.add_argument("--size", default="720,560", help="image size in pixels, width,height")
    r.set_defaults(func=_cmd_render)
    e = sub.add_parser("export", help="write the mesh of a spline: .vtu/.vtk hexahedra, .stl/.obj/.ply/.off/.glb boundary")
    e.add_argument("file")
    e.add_argument("-o", "--output", required=True)
    e.add_argument("--item", type=int, help="the spline of a model to export (default 0)")
    e.add_argument("--plot-points", help="samples per direction: one count or u,v,w")
    e.set_defaults(func=_cmd_export)
    c = sub.add_parser("convert", help="convert between bsolid JSON, geomdl JSON, splinepy JSON and Wolfram text")
    c.add_argument("input")
    c.add_argument("output")
    c.add_argument("--to", choices=["bsolid", "geomdl", "splinepy", "wl"], help="target format (default by extension)")
    c.set_defaults(func=_cmd_convert)
    pa = sub.add_parser("paper", help="write Figures 1-9 of the paper and an index.html gallery")
    pa.add_argument("--out", required=True, help="output folder (created if missing)")
    pa.add_argument("--format", default="png", choices=["png", "svg", "pdf"], help="picture format (default png)")
    pa.set_defaults(func=_cmd_paper)
    ex = sub.add_parser("examples", help="write the paper's models as bsolid JSON files")
    ex.add_argument("--out", required=True)
    ex.set_defaults(func=_cmd_examples)
    d = sub.add_parser("demo", help="print the summary of the paper's examples")
    d.set_defaults(func=_cmd_demo)
    return p


def main(argv=None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse printed its message (or --help)
        return int(exc.code or 0)
    try:
        return args.func(args)
    except (ValueError, TypeError, OSError, ImportError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"bsolid {args.command}: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
