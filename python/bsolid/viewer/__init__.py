"""Interactive 3-D views of splines, meshes and scenes in a browser.

One front-end (``viewer/`` in the repository: three.js and its
OrbitControls, bundled by esbuild into ``static/bsolid-viewer.js``) serves
three hosts:

- a self-contained HTML file, ``Scene.save("x.html")`` or ``bsolid render
  FILE -o x.html``: the bundle and the geometry in one file that opens from
  ``file://`` with no server and no network;
- ``bsolid view FILE``: a local server on 127.0.0.1 (:mod:`bsolid.viewer.server`);
- a notebook widget, :func:`widget` (extra ``bsolid[jupyter]``, :mod:`bsolid.viewer.notebook`), and the
  ``_repr_mimebundle_`` of splines, meshes and scenes.

The geometry travels as binary arrays (docs/viewer-format.md).

>>> from bsolid import plot, shapes, viewer
>>> page = viewer.to_html(plot.Scene().add(shapes.torus(2.0, 1.0)))
>>> page.startswith("<!DOCTYPE html>") and "bsolid-data" in page
True
"""

from __future__ import annotations

import base64
import html
from importlib import resources

from .geometry import MAX_TRIANGLES, decode, encode, scene_of

__all__ = ["encode", "decode", "to_html", "save_html", "page", "bundle", "widget", "MAX_TRIANGLES"]

_BUNDLE = "bsolid-viewer.js"


def bundle() -> str:
    """The front-end's JavaScript module (the built bundle shipped in the
    package). A source checkout builds it with ``make viewer``."""
    f = resources.files(__name__).joinpath("static", _BUNDLE)
    try:
        return f.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RuntimeError(f"the viewer's bundle {_BUNDLE} is not built: run `make viewer` in the source checkout "
                           "(a wheel of bsolid ships it)") from None


def _inline(js: str) -> str:
    # a script element ends at the first "</script": keep it out of the code
    return js.replace("</script", "<\\/script").replace("<!--", "<\\!--")


def page(title, body) -> str:
    """An HTML page of the viewer: the document, the full-window element
    ``#bsolid`` the front-end draws in, then ``body`` (its scripts). The
    self-contained file and the server's view and edit pages are all this."""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="bsolid">
<link rel="icon" href="data:,">
<title>{html.escape(str(title))}</title>
<style>html, body {{ margin: 0; height: 100%; background: #fff; }} #bsolid {{ position: fixed; inset: 0; }}</style>
</head>
<body>
<div id="bsolid"></div>
{body}
</body>
</html>
"""


def _embedded(data, js):
    """The self-contained page's scripts: the geometry (base64), the bundle, the boot."""
    return (f'<script type="application/octet-stream" id="bsolid-data">{data}</script>\n'
            f'<script type="module">{js}</script>\n' + _BOOT)


_BOOT = """<script type="module">
const text = document.getElementById("bsolid-data").textContent.trim();
const bin = atob(text);
const bytes = new Uint8Array(bin.length);
for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
globalThis.bsolidViewer.mount(document.getElementById("bsolid"), { data: bytes });
</script>"""


def to_html(scene, *, title=None) -> str:
    """One self-contained HTML page of a scene (or of one item): the
    front-end and the geometry (gzip, base64) embedded; it opens offline from
    ``file://`` and fetches nothing."""
    scene = scene_of(scene)
    blob = encode(scene)
    t = title if title is not None else (scene.title or "bsolid")
    return page(t, _embedded(base64.b64encode(blob).decode("ascii"), _inline(bundle())))


def save_html(path, scene, *, title=None):
    """Write :func:`to_html` to ``path`` atomically; returns ``path``."""
    from .._files import atomic_write

    atomic_write(path, to_html(scene, title=title).encode("utf-8"))
    return path


def widget(obj, *, edit=False, **scene_options):
    """A notebook widget (anywidget, extra ``bsolid[jupyter]``) showing a
    scene, a spline or a mesh; ``scene_options`` make a new scene
    (``view_point=``, ``boxed=``...) around a single item.

    ``edit=True`` makes it the editor of a solid: drag its control points,
    change weights, refine; ``widget.spline`` is the edited solid, and
    ``widget.observe(callback, names="spline")`` runs ``callback`` after
    every edit (docs/editing.md)."""
    from .notebook import Viewer

    return Viewer(obj, edit=edit, **scene_options)
