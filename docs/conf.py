"""Sphinx configuration of vfdrake's site: ``python -m sphinx -W -b html docs OUT``.

Offline by design: no intersphinx download (pydrake's names link to its reference by URL
pattern, ``_ext/vfdrake_api.py``), no theme asset from the network. Generated at build time
(not committed): ``api/generated/`` (one page per public name), ``reference/generated/`` (the
scenario keys), ``notebooks/generated/`` (the notebooks, executed).
"""

import os
import pathlib
import sys

DOCS = pathlib.Path(__file__).resolve().parent
sys.path[:0] = [str(DOCS / "_ext"), str(DOCS.parent)]  # the extensions; this tree's vfdrake
# The notebooks' kernels import this tree's vfdrake too.
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(DOCS.parent)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])

import vfdrake  # noqa: E402

project = "vfdrake"
author = "vfdrake contributors"
copyright = "vfdrake contributors, BSD-3-Clause"
release = version = vfdrake.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_nb",
    "pydrake_system",
    "vfdrake_api",
    "scenario_reference",
    "site_notebooks",
    "site_links",
]
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "notebooks/generated/replays",
                    "hypotheses/hypotheses.json", "results/results.json",
                    "sensitivity/sensitivity.json"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
suppress_warnings = ["myst.header"]  # pages moved from the README start at "##" headings

# autodoc: Google-style docstrings (Args:, Returns:), signatures with their type hints.
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
# The LeafSystems' "Ports:" sections read as napoleon's Args: "name (size): meaning".
napoleon_custom_sections = [("Ports", "params_style"), ("Input ports", "params_style"),
                            ("Output ports", "params_style")]
add_module_names = False
python_use_unqualified_type_names = True

# MyST and the notebooks: executed at every build; one that raises fails it.
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 600
nb_execution_show_tb = True
nb_merge_streams = True

html_theme = "furo"
html_title = f"vfdrake {release}"
html_static_path = ["_static"]
html_last_updated_fmt = None
html_show_sourcelink = False
pygments_style = "sphinx"
