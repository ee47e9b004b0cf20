"""Sphinx configuration of bsolid's documentation (``make docs``)."""

import os
import sys

import bsolid

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "_ext"))

project = "bsolid"
author = "the bsolid developers"
copyright = "2026, the bsolid developers"
release = version = bsolid.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "**/README.txt"]
templates_path = []
# docs/file-format.md shows the JSON format with "..." for the elided arrays:
# Pygments then highlights it in relaxed mode, which is what we want.
suppress_warnings = ["misc.highlighting_failure"]
# A reference to something the site does not document is an error too.
nitpicky = True

# Markdown chapters (docs/*.md): MyST, with dollar math and GitHub-style tables.
myst_enable_extensions = ["dollarmath", "deflist"]
myst_heading_anchors = 3

# API reference: autodoc reads the docstrings, numpydoc formats them.
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
autodoc_preserve_defaults = True  # angle=2 * math.pi, not 6.283185307179586
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
numpydoc_xref_param_type = False

# The gallery: the paper's figures and the shapes (examples/gallery), run on
# every build; a failing example fails the build.
sphinx_gallery_conf = {
    "examples_dirs": ["../examples/gallery"],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"\.py$",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("bsolid_gallery",),
    "capture_repr": ("__repr__",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 2,
    "write_computation_times": False,
    "only_warn_on_example_error": False,
    "run_stale_examples": True,
}

html_theme = "pydata_sphinx_theme"
html_title = f"bsolid {release}"
html_theme_options = {
    "navigation_depth": 2,
    "header_links_before_dropdown": 4,
    "navbar_align": "left",
    "navbar_persistent": ["search-button"],
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = []
# The chapters (top-level pages) have no section navigation: their wide tables get the room.
html_sidebars = {"*": []}
html_show_sourcelink = False


def _resolve_reexport(app, env, node, contnode):
    """``bsolid.basis`` and the other names that ``bsolid`` re-exports link to
    the module that defines and documents them (``bsolid.splines.basis``)."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    name = target.removeprefix("bsolid.")
    if target == name or "." in name or name not in bsolid.__all__:
        return None
    module = getattr(getattr(bsolid, name), "__module__", "")
    if not module.startswith("bsolid.") or module.split(".")[1].startswith("_"):
        return None
    node["reftarget"] = f"{module}.{name}"
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node.get("refdoc"), app.builder, node["reftype"], node["reftarget"], node, contnode)


def setup(app):
    app.connect("missing-reference", _resolve_reexport)
