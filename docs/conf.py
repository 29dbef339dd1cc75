"""Sphinx configuration of sedtrack's documentation (``make docs``)."""

project = "sedtrack"
author = "the sedtrack developers"
extensions = ["myst_parser", "numpydoc", "sphinx.ext.autodoc"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "make_files_md.py", "tutorial.py"]
myst_heading_anchors = 3
# The API pages document what each object says about itself; numpydoc reads the numpydoc
# sections, and lists no class members it was not asked for.
numpydoc_show_class_members = False
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
html_theme = "alabaster"
html_title = "sedtrack"
suppress_warnings = ["myst.xref_missing"]
