# pytest runs the doctests of docs/*.md (pyproject.toml, testpaths); the
# Sphinx configuration, its extension and the generated gallery are not tests.
collect_ignore = ["conf.py"]
collect_ignore_glob = ["_ext/*", "gallery/*", "reference/*", "_build/*"]
