"""Sphinx configuration of the hbgear documentation."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.abspath(os.path.join(HERE, "..")))   # the package
sys.path.insert(0, os.path.join(HERE, "_ext"))                  # local extensions

import hbgear  # noqa: E402

project = "hbgear"
author = "the hbgear authors"
copyright = "the hbgear authors"
version = release = hbgear.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "exampledoc",
]

# The math is typeset in the reader's browser; nothing is fetched at build time.
root_doc = "index"
exclude_patterns = ["_build"]
templates_path = []
html_theme = "alabaster"
html_static_path = ["_static"]
html_theme_options = {
    "description": "Nonlinear dynamics of gear pairs with backlash",
    "fixed_sidebar": False,
}

autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc sections carry the types
autosummary_generate = False        # the API pages are written out, not generated
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()
nitpicky = False

# The docstrings write command-line options as ``--out`` in plain text too: keep
# "--" as two hyphens rather than an en dash.
smartquotes = False
