"""The ``bsolid`` command line (``bsolid --help``, ``bsolid COMMAND --help``).

Commands: ``info FILE...``, ``render FILE -o OUT``, ``export FILE -o OUT``,
``convert IN OUT``, ``paper --out DIR``, ``examples --out DIR``, ``demo``,
``lattice MESH -o OUT.json``, ``deform MESH --lattice L.json -o OUT``.

Exit codes: 0 done; 1 nothing useful could be written (an export whose mesh
is empty) or out of memory; 2 bad input, a bad file or a missing optional
dependency; 130 interrupted (Ctrl-C); 141 the reader of the output went away
(``bsolid info x.json | head -1``), quietly, as for the C tools that SIGPIPE
ends. Every failure is one line on stderr, never a traceback. Long work shows
a progress bar on a terminal, nothing in a pipe.

Numbers are checked before any work starts: plot points are counts from 2 to
:data:`MAX_PLOT_POINTS` per direction and at most :data:`MAX_SAMPLES` in all;
image sides are at most :data:`MAX_IMAGE_SIDE` pixels. (The library has its
own limits on sizes, for the Python user; these are the command line's.)
"""

from __future__ import annotations

import argparse
import math
import os
import sys

__all__ = ["main", "MAX_PLOT_POINTS", "MAX_SAMPLES", "MAX_IMAGE_SIDE"]

#: Largest ``--plot-points`` count in one direction.
MAX_PLOT_POINTS = 100_000
#: Largest number of samples of one spline (the product of its plot points over its directions).
MAX_SAMPLES = 10_000_000
#: Largest image width or height in pixels.
MAX_IMAGE_SIDE = 10_000

#: The optional module each mesh format needs (both in the extra ``bsolid[io]``).
_MESH_WRITERS = {".vtu": "meshio", ".vtk": "meshio", ".stl": "meshio", ".obj": "meshio", ".ply": "meshio", ".off": "meshio",
                 ".glb": "trimesh", ".gltf": "trimesh"}
_FORMAT_NAMES = {"bsolid": "bsolid JSON", "geomdl": "geomdl JSON", "splinepy": "splinepy JSON", "wl": "Wolfram text"}


class UsageError(ValueError):
    """A user mistake on the command line."""


class _Parser(argparse.ArgumentParser):
    """argparse's parser with its errors on one line (``bsolid render: argument
    --size: ...``) instead of the usage text and then the error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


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


# ----- argument types: ranges checked while parsing, before any work ----------------------


def _numbers(text, kind):
    parts = text.replace(",", " ").split()
    if not parts:
        raise argparse.ArgumentTypeError(f"numbers separated by commas are needed, got {text!r}")
    try:
        return [kind(x) for x in parts]
    except (ValueError, OverflowError):
        what = "whole numbers" if kind is int else "numbers"
        raise argparse.ArgumentTypeError(f"{what} separated by commas are needed, got {text!r}") from None


def _plot_points(text):
    """One count, or one per direction (u,v or u,v,w), each from 2 to MAX_PLOT_POINTS."""
    counts = _numbers(text, int)
    if len(counts) > 3:
        raise argparse.ArgumentTypeError(f"one count or one per direction (at most 3) is needed, got {len(counts)}")
    for c in counts:
        if not 2 <= c <= MAX_PLOT_POINTS:
            raise argparse.ArgumentTypeError(f"each count must be from 2 to {MAX_PLOT_POINTS}, got {c}")
    return counts


def _image_size(text):
    from . import plot

    size = _numbers(text, int)
    try:
        size = plot.checked_image_size(size)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if max(size) > MAX_IMAGE_SIDE:
        raise argparse.ArgumentTypeError(f"width and height must be at most {MAX_IMAGE_SIDE} pixels on the command line, got {max(size)}")
    return list(size)


def _view_point(text):
    from . import plot

    try:
        return list(plot.checked_view_point(_numbers(text, float)))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _opacity(text):
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a number in [0, 1] is needed, got {text!r}") from None
    if not 0 <= x <= 1:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return x


# ----- reading and choosing items -------------------------------------------------------------


def _read(path):
    """The entries (name, spline, metadata) of any file bsolid reads. A bsolid
    JSON file keeps its names and metadata; the peers' formats and Wolfram text
    have none. The file's own metadata is the ``metadata`` attribute of the list
    when io's ``load_model`` provides it."""
    from . import io

    if os.path.splitext(str(path))[1].lower() not in (".wl", ".m", ".txt"):
        try:
            return io.load_model(path)
        except io.FileFormatError:
            pass  # not bsolid JSON, or a broken one: read_any tells the formats apart and says what is wrong
    return [io.Entry(None, s) for s in io.read_any(path)]


def _label(entries, k):
    name = entries[k].name
    return repr(name) if name is not None else f"item {k}"


def _names(entries):
    return ", ".join(_label(entries, k) for k in range(len(entries)))


def _pick(entries, item, path):
    """The index of ``--item`` (a stored name, else an index from 0)."""
    hits = [k for k, e in enumerate(entries) if e.name == item]
    if len(hits) == 1:
        return hits[0]
    if hits:
        raise UsageError(f"--item {item!r}: {path} holds {len(hits)} splines of that name (items {', '.join(map(str, hits))}): give the index")
    try:
        k = int(item)
    except ValueError:
        raise UsageError(f"no item {item!r} in {path}: it holds {_names(entries)}") from None
    if not 0 <= k < len(entries):
        raise UsageError(f"--item {k} is out of range: {path} holds {len(entries)} spline(s), items 0 to {len(entries) - 1} ({_names(entries)})")
    return k


def _choose(entries, items, path):
    return list(range(len(entries))) if not items else [_pick(entries, it, path) for it in items]


def _described(entries, chosen):
    if len(chosen) == 1:
        return _label(entries, chosen[0])
    return f"{len(chosen)} splines: {', '.join(_label(entries, k) for k in chosen)}"


def _counts_for(s, counts):
    """``--plot-points`` for spline ``s``, refused above MAX_SAMPLES samples in all."""
    if counts is None:
        return None
    from .splines import BSplineCurve, BSplineSolid

    nd = s._NDIR
    kind = "curve" if isinstance(s, BSplineCurve) else ("solid" if isinstance(s, BSplineSolid) else "surface")
    if len(counts) not in (1, nd):
        raise UsageError(f"--plot-points needs 1{'' if nd == 1 else f' or {nd}'} count(s) for a {kind}, got {len(counts)}")
    full = counts * nd if len(counts) == 1 else counts
    total = math.prod(full)
    if total > MAX_SAMPLES:
        raise UsageError(f"--plot-points {' x '.join(map(str, full))} makes {total} samples, more than the command line's limit of {MAX_SAMPLES}")
    return full[0] if nd == 1 else list(full)


# ----- commands -----------------------------------------------------------------------------------


def _short_json(obj, limit=200):
    import json

    text = json.dumps(obj, ensure_ascii=False, default=str)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _info_one(entries):
    import numpy as np

    from .splines import BSplineSolid

    meta = getattr(entries, "metadata", None)
    if meta:
        print(f"metadata {_short_json(meta)}")
    for k, e in enumerate(entries):
        s = e.spline
        print(f"[{k}] {e.name}: {s!r}" if e.name is not None else f"[{k}] {s!r}")
        if e.metadata:
            print(f"    metadata {_short_json(e.metadata)}")
        nd = s._NDIR
        degs = [s.degree] if nd == 1 else s.degree
        kn = [s.knots] if nd == 1 else s.knots
        for d in range(nd):
            print(f"    {'uvw'[d]}: degree {degs[d]}, {len(kn[d])} knots {np.array2string(np.asarray(kn[d]), precision=4, max_line_width=200, threshold=12)}")
        if isinstance(s, BSplineSolid) and s.dim == 3:
            try:
                print(f"    volume {s.volume():.12g}, centroid {np.array2string(s.centroid(), precision=6)}")
                print(f"    {str(s.validity_report()).splitlines()[0]}")
            except ValueError as exc:  # a valid file whose solid the analysis cannot handle
                print(f"    volume and validity not computed: {_first_line(exc)}")


def _cmd_info(args):
    rc = 0
    for path in args.file:
        if len(args.file) > 1:
            print(f"{path}:")
        try:
            entries = _read(path)
        except (ValueError, OSError) as exc:  # report it, go on with the other files
            sys.stdout.flush()
            _error("info", _first_line(exc))
            rc = 2
            continue
        _info_one(entries)
    return rc


def _style(args):
    style = {}
    if args.color:
        style["color"] = args.color
    if args.opacity is not None:
        style["opacity"] = args.opacity
    return style


def _cmd_render(args):
    if args.backend == "pyvista":
        from . import _extras

        _extras.require("pyvista", "vtk", "render --backend pyvista")
    scene, entries, chosen = _scene_of_file(args)
    scene.save(args.output, backend=args.backend)
    print(f"wrote {args.output}: {_described(entries, chosen)}")
    return 0


def _scene_of_file(args):
    """The scene ``render`` and ``view`` draw: the chosen splines of FILE."""
    from . import plot

    entries = _read(args.file)
    chosen = _choose(entries, args.item, args.file)
    counts = [_counts_for(entries[k].spline, args.plot_points) for k in chosen]
    scene = plot.Scene(view_point=args.view_point, boxed=args.boxed, axes=args.axes, image_size=args.size)
    for k, pp in zip(chosen, counts):
        s = entries[k].spline
        if args.lattice:
            scene = scene.add(plot.Lattice(s))
        opt = {"field": args.field} if getattr(args, "field", None) else {}
        scene = scene.add(s, plot_points=pp, cells=args.cells, name=entries[k].name, **opt, **_style(args))
    return scene, entries, chosen


def _serve(srv, args, what, hint):
    """Run a viewer's server until Ctrl-C: print the URL (and open the
    browser unless --no-browser)."""

    def ready(url):
        print(f"bsolid {args.command}: {what} at {url}", flush=True)
        print(f"press Ctrl-C to stop{hint}", flush=True)
        if not args.no_browser:
            import webbrowser

            webbrowser.open(url)

    srv.run(ready)


def _cmd_view(args):
    from .viewer import server

    host = server.check_host(args.host, args.allow_remote)
    scene, entries, chosen = _scene_of_file(args)
    srv = server.ViewServer.of(scene, host=host, port=args.port, title=f"bsolid view {os.path.basename(args.file)}")
    _serve(srv, args, _described(entries, chosen), "")
    print("bsolid view: stopped", flush=True)
    return 0


def _cmd_edit(args):
    from .viewer import edit, server

    host = server.check_host(args.host, args.allow_remote)
    try:
        session = edit.EditSession(args.file, item=args.item, mesh=args.mesh)
    except ValueError as exc:
        raise UsageError(_first_line(exc)) from None
    srv = server.EditServer(session, host=host, port=args.port, title=f"bsolid edit {os.path.basename(args.file)}")
    _serve(srv, args, f"{session.name or 'the solid'} of {args.file}", " (unsaved changes are lost)")
    print("bsolid edit: stopped" + (" with unsaved changes" if session.dirty else ""), flush=True)
    return 0


def _cmd_export(args):
    from . import _extras, io
    from .mesh import HexMesh
    from .splines import BSplineCurve

    ext = os.path.splitext(str(args.output))[1].lower()
    if ext not in _MESH_WRITERS:
        raise UsageError(f"path must end in .vtu, .vtk, .stl, .obj, .ply, .off, .glb or .gltf, got {args.output!r}")
    if not args.bezier:
        _extras.require(_MESH_WRITERS[ext], "io", f"writing {ext}")
    entries = _read(args.file)
    if args.item is not None:
        k = _pick(entries, args.item, args.file)
    elif len(entries) == 1:
        k = 0
    else:
        raise UsageError(f"{args.file} holds {len(entries)} splines ({_names(entries)}): choose one with --item NAME or --item INDEX")
    s, label = entries[k].spline, _label(entries, k)
    if args.bezier:
        if ext != ".vtu":
            raise UsageError(f"--bezier writes .vtu only (VTK's Bézier cells), got {args.output!r}")
        _extras.require("vtkmodules", "vtk", "--bezier")
        from . import iga

        io.export_mesh(args.output, s, cells="bezier")
        print(f"wrote {args.output}: {label}, {iga.extract(s).elements} Bézier cells")
        return 0
    if isinstance(s, BSplineCurve):
        raise UsageError(f"{label} is a curve: export writes the meshes of surfaces and solids")
    mesh = s.mesh(_counts_for(s, args.plot_points))
    if ext in (".vtu", ".vtk"):
        count, what = len(mesh.cells), ("hexahedra" if isinstance(mesh, HexMesh) else "quads")
    else:
        count, what = len(mesh.boundary(triangles=True) if isinstance(mesh, HexMesh) else mesh.triangles()), "triangles"
    if count == 0:
        _error("export", f"nothing written: the mesh of {label} has no {what}, so {args.output} would be empty")
        return 1
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        io.export_mesh(args.output, mesh)
    incomplete = False
    for w in caught:
        print(f"bsolid export: warning: {w.message}", file=sys.stderr)
        incomplete |= issubclass(w.category, io.ExportWarning)
    print(f"wrote {args.output}: {label}, {count} {what}")
    # exit code 0 only when the file holds what was asked for
    return 1 if incomplete else 0


def _cmd_voxelize(args):
    import io as _io

    import numpy as np

    from ._files import atomic_write
    from .splines import BSplineSolid

    ext = os.path.splitext(str(args.output).rstrip("/"))[1].lower()
    if ext not in (".npz", ".zarr"):
        raise UsageError(f"-o {args.output!r}: the occupancy is written as OUT.npz (numpy, in memory) or OUT.zarr (bsolid.dask, chunked)")
    if (args.shape is None) == (args.pitch is None):
        raise UsageError("voxelize needs exactly one of --shape N [N N] or --pitch H [H H]")
    for name, values in (("--shape", args.shape), ("--pitch", args.pitch), ("--chunks", args.chunks)):
        if values is not None and len(values) not in (1, 3):
            raise UsageError(f"{name} takes one number or three (x y z), got {len(values)}")
    if ext == ".npz" and args.chunks is not None:
        raise UsageError("--chunks is for OUT.zarr (blocks computed and written one by one); OUT.npz is computed in memory")
    if os.path.exists(args.output) and not args.overwrite:
        raise UsageError(f"{args.output} exists; pass --overwrite to replace it")
    entries = _read(args.file)
    solids = [k for k, e in enumerate(entries) if isinstance(e.spline, BSplineSolid)]
    if args.item is not None:
        k = _pick(entries, args.item, args.file)
    elif len(solids) == 1:
        k = solids[0]
    elif not solids:
        raise UsageError(f"{args.file} holds no solid ({_names(entries)}): voxelize takes a solid")
    else:
        raise UsageError(f"{args.file} holds {len(solids)} solids ({_names(entries)}): choose one with --item NAME or --item INDEX")
    s, label = entries[k].spline, _label(entries, k)
    if not isinstance(s, BSplineSolid):
        raise UsageError(f"{label} is not a solid: voxelize takes a solid")
    kw = dict(shape=args.shape, pitch=args.pitch, tol=args.tol)
    kw = {key: (v[0] if isinstance(v, list) and len(v) == 1 else v) for key, v in kw.items() if v is not None}
    bar = _Progress()
    if ext == ".npz":
        from .analysis import _voxelize

        vox = _voxelize(s, kw.get("pitch"), kw.get("shape"), kw.get("tol"), progress=bar)  # in slabs: progress
        occ = vox.occupancy
        buf = _io.BytesIO()
        np.savez_compressed(buf, occupancy=occ, origin=vox.origin, pitch=vox.pitch)
        atomic_write(args.output, buf.getvalue())
        inside = float(occ.mean())
    else:
        from . import dask as bd

        chunks = 128 if args.chunks is None else (args.chunks[0] if len(args.chunks) == 1 else tuple(args.chunks))
        vox = bd.voxelize(s, chunks=chunks, **kw)
        occ = vox.occupancy
        from dask.callbacks import Callback

        class Blocks(Callback):
            def _start_state(self, dsk, state):
                self.total = sum(len(state[key]) for key in ("ready", "waiting", "running")) or 1
                self.done = 0

            def _posttask(self, key, result, dsk, state, worker_id):
                self.done += 1
                bar(min(self.done, self.total), self.total, "tasks")

        with Blocks():
            bd.to_zarr(occ, args.output, overwrite=args.overwrite,
                       attrs={"origin": vox.origin.tolist(), "pitch": vox.pitch.tolist(), "item": entries[k].name or k})
        if bar.tty:
            bar.stream.write("\n")
        import dask.array as da

        inside = float(da.from_zarr(args.output).mean().compute())
    print(f"wrote {args.output}: {label}, {' x '.join(map(str, occ.shape))} voxels of pitch "
          f"{' x '.join(f'{h:.6g}' for h in vox.pitch)}, {100 * inside:.1f} % inside; first centre "
          f"{[round(x, 6) for x in vox.origin.tolist()]}")
    return 0


def _cmd_convert(args):
    import numpy as np

    from . import io, wl
    from ._files import atomic_write

    to = args.to
    if to is None:
        ext = os.path.splitext(args.output)[1].lower()
        to = {".json": "bsolid", ".wl": "wl", ".m": "wl"}.get(ext)
        if to is None:
            raise UsageError(f"cannot tell the target format of {args.output!r}: give --to bsolid|geomdl|splinepy|wl")
    entries = _read(args.input)
    file_meta = getattr(entries, "metadata", None)
    chosen = _choose(entries, args.item, args.input)
    closed = [k for k in chosen if np.any(entries[k].spline.closed)]
    if closed and to in ("geomdl", "splinepy") and not args.clamp:
        raise UsageError(f"{to} has no closed (periodic) splines, and {', '.join(_label(entries, k) for k in closed)} "
                         f"{'is' if len(closed) == 1 else 'are'} closed: give --clamp to write clamped copies (the same geometry, open knot vectors)")
    out = []
    for k in chosen:
        e = entries[k]
        s = e.spline.clamped() if args.clamp and k in closed else e.spline
        out.append(io.Entry(e.name, s, e.metadata))
    if to == "bsolid":
        io.save(args.output, out, metadata=file_meta)
    elif to == "geomdl":
        io.write_geomdl(args.output, out)
    elif to == "splinepy":
        io.write_splinepy(args.output, out)
    elif to == "wl":
        if len(out) != 1:
            raise UsageError(f"Wolfram text holds one mesh, and {args.input} holds {len(out)} splines ({_names(entries)}): choose one with --item")
        atomic_write(args.output, (wl.dumps(out[0].spline) + "\n").encode())
    if to != "bsolid":
        lost = [w for w, has in (("names", any(e.name is not None for e in out)),
                                 ("metadata", bool(file_meta) or any(e.metadata for e in out))) if has]
        if lost:
            _error("convert", f"note: {_FORMAT_NAMES[to]} holds no {' or '.join(lost)}, so {args.output} has the splines without their {' and '.join(lost)}")
    clamped = f"; clamped copies of {', '.join(_label(entries, k) for k in closed)}" if args.clamp and closed else ""
    print(f"wrote {args.output} ({to}{clamped})")
    return 0


def _cmd_paper(args):
    from . import paper

    files = paper.figures(args.out, fmt=args.format, progress=_Progress())
    views = sum(1 for f in files[:-1] if f.endswith(".html"))
    print(f"wrote {len(files) - 1 - views} figures, {views} interactive views (.html) and {files[-1]}")
    return 0


def _cmd_examples(args):
    from . import io, paper, shapes

    os.makedirs(args.out, exist_ok=True)
    models = {
        "curve_2d": paper.curve_2d(), "curve_3d": paper.curve_3d(), "random_surface": paper.random_surface(),
        "ring_surface": paper.ring_surface(), "ring_solid": paper.ring_solid(), "first_example": paper.first_example(),
        "nurbs_example": paper.nurbs_example(), "hollow_cylinder": paper.hollow_cylinder_step(4),
        "torus": shapes.torus(), "helix": shapes.helix(tolerance=1e-4),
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


# ----- free-form deformation: bsolid lattice, bsolid deform (bsolid.ffd) ----------------------------

#: Largest ``--shape`` count of ``bsolid lattice`` in one direction.
MAX_LATTICE_SIDE = 1000
#: Vertices per block of ``bsolid deform``: the progress bar moves once per block.
_DEFORM_BLOCK = 1 << 16


def _mesh_path(path, what):
    """A mesh path whose extension bsolid.ffd reads or writes, checked before any work."""
    from . import ffd

    ext = os.path.splitext(str(path))[1].lower()
    if ext not in ffd.MESH_FORMATS:
        raise UsageError(f"{what} {path!r} must end in {', '.join(ffd.MESH_FORMATS)}")
    return ext


def _volume_text(mesh):
    return f"{mesh.volume():.12g}" if mesh.is_closed() else "none (the surface is not closed)"


def _cmd_lattice(args):
    from . import _extras, ffd

    _extras.require(ffd.MESH_FORMATS[_mesh_path(args.mesh, "MESH")], "io", "bsolid lattice")
    if not str(args.output).lower().endswith(".json"):
        raise UsageError(f"-o {args.output!r}: a lattice is written as bsolid JSON, so OUT must end in .json")
    for name, values, top in (("--shape", args.shape, MAX_LATTICE_SIDE), ("--degree", args.degree, MAX_LATTICE_SIDE - 1)):
        if len(values) not in (1, 3):
            raise UsageError(f"{name} takes one number or three (u v w), got {len(values)}")
        if not all(1 <= v <= top for v in values):
            raise UsageError(f"{name} takes numbers from 1 to {top} on the command line, got {' '.join(map(str, values))}")
    mesh = ffd.read_mesh(args.mesh)
    f = ffd.FFD.around(mesh.points, shape=args.shape if len(args.shape) == 3 else args.shape[0],
                       degree=args.degree if len(args.degree) == 3 else args.degree[0], padding=args.padding)
    ffd.save(args.output, f)
    lo, hi = f.box
    print(f"wrote {args.output}: a {' x '.join(map(str, f.shape))} lattice of degree {', '.join(map(str, f.lattice.degree))} "
          f"around the {len(mesh.points)} vertices of {args.mesh}, box {[round(x, 6) for x in lo.tolist()]} to {[round(x, 6) for x in hi.tolist()]}")
    return 0


def _cmd_deform(args):
    import warnings

    import numpy as np

    from . import _extras, ffd
    from .mesh import TriangleMesh

    _extras.require(ffd.MESH_FORMATS[_mesh_path(args.mesh, "MESH")], "io", "bsolid deform")
    _extras.require(ffd.MESH_FORMATS[_mesh_path(args.output, "-o")], "io", "bsolid deform")
    mesh = ffd.read_mesh(args.mesh)
    f = ffd.load(args.lattice, outside=args.outside)
    V = np.asarray(mesh.points)
    out = np.empty_like(V)
    bar = _Progress()
    n = len(V)
    outside = 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # in blocks, so that a big mesh shows its progress (the embedding by
        # inversion is the slow part for a lattice that is not a box)
        for start in range(0, n, _DEFORM_BLOCK):
            if n > _DEFORM_BLOCK:
                bar(start, n, "vertices")
            part = f.embed(V[start:start + _DEFORM_BLOCK])
            out[start:start + _DEFORM_BLOCK] = part.deform()
            outside += int((~part.inside).sum())
        if n > _DEFORM_BLOCK:
            bar(n, n, "done")
    bent = TriangleMesh(out, mesh.cells)
    ffd.write_mesh(args.output, bent)
    seen = set()
    for w in caught:
        if str(w.message) not in seen:
            seen.add(str(w.message))
            print(f"bsolid deform: warning: {w.message}", file=sys.stderr)
    kept = f"; {outside} outside the lattice, left where they were" if outside else ""
    print(f"wrote {args.output}: {n} vertices, {len(mesh.cells)} triangles{kept}; volume before {_volume_text(mesh)}, after {_volume_text(bent)}")
    return 0


def _version():
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("bsolid")
    except PackageNotFoundError:  # run from a source tree that is not installed
        from . import __version__

        return __version__


_EPILOG = """exit codes: 0 done; 1 nothing written (an empty mesh) or out of memory; 2 bad input, a bad file
or a missing optional dependency; 130 interrupted; 141 the reader of the output went away"""

_PLOT_POINTS_HELP = f"samples per direction: one count or u,v,w, each from 2 to {MAX_PLOT_POINTS}, at most {MAX_SAMPLES} in all (default: by the knot spans)"
_FILE_HELP = "a bsolid, geomdl or splinepy JSON file, or Wolfram text (.wl, .m)"


def _scene_options(p, verb):
    p.add_argument("--item", action="append", metavar="NAME|INDEX",
                   help=f"{verb} only this spline of a model, by its stored name or its index from 0 (repeat it for several; default: all)")
    p.add_argument("--plot-points", type=_plot_points, metavar="N|U,V,W", help=_PLOT_POINTS_HELP)
    p.add_argument("--view-point", type=_view_point, metavar="X,Y,Z", default=[1.3, -2.4, 2.0], help="Mathematica's ViewPoint x,y,z (default 1.3,-2.4,2)")
    p.add_argument("--lattice", action="store_true", help="draw the control lattice (the paper's Meshing)")
    p.add_argument("--cells", action="store_true", help="draw every cell, as MakePolyhedrons does")
    p.add_argument("--color", help="face colour (a matplotlib colour name or #rrggbb)")
    p.add_argument("--opacity", type=_opacity, help="face opacity in [0, 1]")
    p.add_argument("--field", choices=["det_J"], help="colour solids by a point field, with a colour bar (pictures, .html and view)")
    p.add_argument("--boxed", action=argparse.BooleanOptionalAction, default=True, help="draw the bounding box (Boxed)")
    p.add_argument("--axes", action="store_true", help="draw axes")


def _parser():
    p = _Parser(prog="bsolid", description="B-spline and NURBS solids: information, pictures, meshes, conversions and the paper's examples.",
                                epilog=_EPILOG)
    p.add_argument("--version", action="version", version=f"bsolid {_version()}", help="print the version of bsolid and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", help="one of the commands below; bsolid COMMAND --help for its options")
    i = sub.add_parser("info", help="names, kinds, degrees, knots, domain, volume and validity of the splines in each FILE")
    i.add_argument("file", nargs="+", metavar="FILE", help=_FILE_HELP + "; several files are listed one after the other")
    i.set_defaults(func=_cmd_info)
    r = sub.add_parser("render", help="draw the splines of FILE to a PNG, SVG or PDF, or an interactive HTML file",
                       description="Draw the splines of FILE (all of them, or those chosen with --item) to a picture, "
                                   "or to one self-contained interactive HTML file (.html: opens offline, no server).")
    r.add_argument("file", metavar="FILE", help=_FILE_HELP)
    r.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.png, OUT.svg, OUT.pdf or OUT.html (interactive)")
    _scene_options(r, "draw")
    r.add_argument("--size", type=_image_size, metavar="W,H", default=[720, 560], help=f"image size in pixels, width,height, each from 16 to {MAX_IMAGE_SIDE} (default 720,560)")
    r.add_argument("--backend", choices=["matplotlib", "pyvista"], default="matplotlib",
                   help="matplotlib (default) or pyvista (PNG only; needs pip install bsolid[vtk])")
    r.set_defaults(func=_cmd_render)
    v = sub.add_parser("view", help="show the splines of FILE in the browser, to turn, cut and look into",
                       description="Serve an interactive view of FILE on this machine (127.0.0.1, a random port and a random "
                                   "token in the URL) and open it in the default browser. Ctrl-C stops it.")
    v.add_argument("file", metavar="FILE", help=_FILE_HELP)
    _scene_options(v, "show")
    v.add_argument("--port", type=int, default=0, help="the port to listen on (default: a free one)")
    v.add_argument("--no-browser", action="store_true", help="print the URL only; do not open a browser")
    v.add_argument("--host", default="127.0.0.1", help="the address to listen on (default 127.0.0.1; another needs --allow-remote)")
    v.add_argument("--allow-remote", action="store_true", help="allow a --host that is not the loopback address")
    v.set_defaults(func=_cmd_view, size=[720, 560])
    ed = sub.add_parser("edit", help="edit a solid of FILE in the browser: move control points, change weights, refine; Save writes FILE",
                        description="Serve the editor of a solid of FILE (bsolid JSON) on this machine (127.0.0.1, a random port and "
                                    "token) and open it in the default browser. Save writes FILE back atomically, and refuses "
                                    "when FILE changed on disk meanwhile; Save as writes a new file beside it. Ctrl-C stops it.")
    ed.add_argument("file", metavar="FILE", help="a bsolid JSON file")
    ed.add_argument("--item", metavar="NAME|INDEX", help="the solid to edit, by name or index (needed when FILE holds several)")
    ed.add_argument("--mesh", metavar="MESH", help="a triangle mesh embedded in the solid (a lattice of bsolid lattice): it deforms live "
                                                   "as the lattice is edited, and Export mesh writes it deformed")
    ed.add_argument("--port", type=int, default=0, help="the port to listen on (default: a free one)")
    ed.add_argument("--no-browser", action="store_true", help="print the URL only; do not open a browser")
    ed.add_argument("--host", default="127.0.0.1", help="the address to listen on (default 127.0.0.1; another needs --allow-remote)")
    ed.add_argument("--allow-remote", action="store_true", help="allow a --host that is not the loopback address")
    ed.set_defaults(func=_cmd_edit)
    e = sub.add_parser("export", help="write the mesh of a spline: .vtu/.vtk hexahedra, .stl/.obj/.ply/.off/.glb boundary",
                       description="Write the mesh of one spline of FILE. A file of several splines needs --item; a mesh with "
                                   "nothing to write (no cells, or an empty boundary) writes no file and exits with code 1.")
    e.add_argument("file", metavar="FILE", help=_FILE_HELP)
    e.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.vtu or OUT.vtk (hexahedra with point data), or OUT.stl, .obj, .ply, .off, .glb, .gltf (boundary triangles)")
    e.add_argument("--item", metavar="NAME|INDEX", help="the spline to export, by its stored name or its index from 0 (needed when FILE holds several)")
    e.add_argument("--plot-points", type=_plot_points, metavar="N|U,V,W", help=_PLOT_POINTS_HELP)
    e.add_argument("--bezier", action="store_true", help="OUT.vtu of the exact rational Bézier cells (one per knot-span element; needs pip install bsolid[vtk])")
    e.set_defaults(func=_cmd_export)
    vx = sub.add_parser("voxelize", help="write the voxel occupancy of a solid: OUT.npz (in memory) or OUT.zarr (chunked)",
                        description="Mark the voxels of a grid over the solid's control-net box whose centres lie inside "
                                    "the solid (an inversion of the centre converges; docs/scale.md). OUT.npz holds "
                                    "occupancy, origin (the first centre) and pitch; OUT.zarr the occupancy, with origin "
                                    "and pitch as attributes, computed and written block by block (needs pip install bsolid[dask]).")
    vx.add_argument("file", metavar="FILE", help=_FILE_HELP)
    vx.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.npz or OUT.zarr")
    vx.add_argument("--shape", type=int, nargs="+", metavar="N", help="voxels per axis: one number or three")
    vx.add_argument("--pitch", type=float, nargs="+", metavar="H", help="the voxel size: one number or three")
    vx.add_argument("--chunks", type=int, nargs="+", metavar="C", help="OUT.zarr's blocks per axis (default 128)")
    vx.add_argument("--tol", type=float, help="the inversion's tolerance (default 1e-12 of the control net's size)")
    vx.add_argument("--item", metavar="NAME|INDEX", help="the solid, by its stored name or its index from 0 (needed when FILE holds several)")
    vx.add_argument("--overwrite", action="store_true", help="replace OUT when it exists")
    vx.set_defaults(func=_cmd_voxelize)
    c = sub.add_parser("convert", help="convert between bsolid JSON, geomdl JSON, splinepy JSON and Wolfram text",
                       description="Convert a file of splines. To bsolid JSON the names and metadata are kept; geomdl and "
                                   "splinepy JSON and Wolfram text hold none (a note on stderr says what was left out). "
                                   "geomdl and splinepy have no closed splines: --clamp writes clamped copies of them.")
    c.add_argument("input", metavar="IN", help="the file to read: " + _FILE_HELP)
    c.add_argument("output", metavar="OUT", help="the file to write (.json is bsolid JSON unless --to says otherwise; .wl and .m Wolfram text)")
    c.add_argument("--to", choices=["bsolid", "geomdl", "splinepy", "wl"], help="target format (default by the extension of OUTPUT)")
    c.add_argument("--clamp", action="store_true", help="write closed (periodic) splines as clamped copies with open knot vectors, the same geometry")
    c.add_argument("--item", action="append", metavar="NAME|INDEX", help="convert only this spline, by name or index (repeat it for several; default: all)")
    c.set_defaults(func=_cmd_convert)
    pa = sub.add_parser("paper", help="write Figures 1-9 of the paper and an index.html gallery")
    pa.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    pa.add_argument("--format", default="png", choices=["png", "svg", "pdf"], help="picture format (default png)")
    pa.set_defaults(func=_cmd_paper)
    ex = sub.add_parser("examples", help="write the paper's models as bsolid JSON files")
    ex.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    ex.set_defaults(func=_cmd_examples)
    d = sub.add_parser("demo", help="print the summary of the paper's examples")
    d.set_defaults(func=_cmd_demo)
    _ffd_parsers(sub)
    return p


_MESH_HELP = "a triangle mesh: .stl, .obj, .ply, .off, .vtu, .vtk (meshio) or .glb, .gltf (trimesh)"


def _ffd_parsers(sub):
    """The subcommands of free-form deformation (docs/ffd.md)."""
    la = sub.add_parser("lattice", help="write a box lattice around a mesh, for bsolid deform",
                        description="Write a box lattice (B-spline, clamped uniform knots) around the vertices of MESH as bsolid JSON: "
                                    "move its control points (by hand, or in Python with bsolid.ffd), then bend the mesh with bsolid deform.")
    la.add_argument("mesh", metavar="MESH", help=_MESH_HELP)
    la.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.json, the lattice")
    la.add_argument("--shape", type=int, nargs="+", default=[4], metavar="N", help="control points per direction: N, or NU NV NW (default 4)")
    la.add_argument("--degree", type=int, nargs="+", default=[3], metavar="P", help="degree per direction: P, or PU PV PW (default 3)")
    la.add_argument("--padding", type=float, default=0.05, help="the box beyond the mesh, a fraction of its longest side (default 0.05)")
    la.set_defaults(func=_cmd_lattice)
    de = sub.add_parser("deform", help="bend a mesh with a lattice written by bsolid lattice",
                        description="Embed the vertices of MESH in the undeformed lattice of LATTICE and write them where the "
                                    "(moved) lattice takes them: the triangles, their order and the vertex order are kept. "
                                    "Prints the enclosed volume before and after for a closed mesh.")
    de.add_argument("mesh", metavar="MESH", help=_MESH_HELP)
    de.add_argument("--lattice", required=True, metavar="LATTICE", help="a lattice file of bsolid lattice (bsolid JSON)")
    de.add_argument("-o", "--output", required=True, metavar="OUT", help="the bent mesh, in any format MESH may have")
    de.add_argument("--outside", choices=["keep", "raise"], default="keep",
                    help="vertices outside the lattice: leave them where they are (keep, default) or stop with an error (raise)")
    de.set_defaults(func=_cmd_deform)


# ----- errors and exit codes ---------------------------------------------------------------------


def _first_line(exc):
    text = str(exc)
    return text.splitlines()[0] if text.strip() else type(exc).__name__


def _error(command, msg):
    print(f"bsolid {command}: {msg}", file=sys.stderr)


def _run(argv):
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse printed its message (or --help, --version)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        return args.func(args)
    except BrokenPipeError:
        raise
    except MemoryError as exc:
        pp = getattr(args, "plot_points", None)
        asked = f" (--plot-points {','.join(map(str, pp))})" if pp else ""
        _error(args.command, f"out of memory: {_first_line(exc) if str(exc) else 'the request is too large for this machine'}{asked}")
        return 1
    except ModuleNotFoundError as exc:
        from . import _extras

        msg = _first_line(exc)
        top = (exc.name or "").split(".")[0]
        if top in _extras.EXTRAS and "pip install" not in msg:
            msg = _extras.message(top)
        _error(args.command, msg)
        return 2
    except (ValueError, TypeError, OSError, ImportError) as exc:
        _error(args.command, _first_line(exc))
        return 2


def main(argv=None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    try:
        rc = _run(argv)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at the interpreter's exit
        return rc
    except KeyboardInterrupt:
        print("bsolid: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Python's advice (signal docs, "Note on SIGPIPE"): point stdout at devnull so that
        # the interpreter's last flush does not fail again.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):  # stdout is not a file (captured in tests)
            pass
        return 141


if __name__ == "__main__":
    raise SystemExit(main())
