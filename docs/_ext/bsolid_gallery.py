"""A sphinx-gallery image scraper for bsolid's pictures.

``bsolid.plot.Scene`` draws on a matplotlib Figure that pyplot does not know
(``Scene.figure()``), and ``plot.plot_basis`` returns such a Figure, so the
matplotlib scraper sees neither. This one picks up every Scene and every
Figure outside pyplot that a code block leaves in the example's globals and
has not been drawn before, in the order the names were first bound, and
renders it with bsolid's own renderer (``Scene.save``).
"""

from sphinx_gallery.scrapers import figure_rst

_seen = {}


def scraper(block, block_vars, gallery_conf):
    from matplotlib.figure import Figure

    from bsolid.plot import Scene

    seen = _seen.setdefault(block_vars["src_file"], [])
    images = []
    for value in list(block_vars["example_globals"].values()):
        is_scene = isinstance(value, Scene)
        if not (is_scene or (isinstance(value, Figure) and value.canvas.manager is None)):
            continue
        if any(value is old for old in seen):
            continue
        seen.append(value)
        path = next(block_vars["image_path_iterator"])
        if is_scene:
            value.save(path)
        else:
            value.savefig(path, dpi=value.dpi)
        images.append(path)
    return figure_rst(images, gallery_conf["src_dir"])


def _get_sg_image_scraper():
    return scraper
