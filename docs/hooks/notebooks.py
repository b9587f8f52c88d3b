"""MkDocs hook: the notebooks of examples/ become pages of the site.

``examples/NAME.ipynb`` is added to the site's files as ``examples/NAME.ipynb`` (the page
``examples/NAME.html``), which mkdocs-jupyter renders as saved (``execute: false``; the test suite
runs the notebooks). The hook runs before the plugin sees the files. A notebook shows in the
navigation once mkdocs.yml's nav names it, e.g. ``- Tutorial: examples/quickstart.ipynb``.

The file is a real one, read in place from the checkout (``src_dir`` the repository root):
mkdocs-jupyter wraps each notebook's ``File`` and finds its path from ``src_dir``, so a
generated file (``File.generated``, no ``src_dir``) would not do.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.plugins import event_priority
from mkdocs.structure.files import File, Files

EXAMPLES_DIR = "examples"


@event_priority(100)  # before mkdocs-jupyter's on_files picks the notebooks up
def on_files(files: Files, config: MkDocsConfig) -> Files:
    """Add every examples/*.ipynb of the checkout (none yet: nothing is added)."""
    root = Path(config.config_file_path).resolve().parent
    for notebook in sorted((root / EXAMPLES_DIR).glob("*.ipynb")):
        src_uri = f"{EXAMPLES_DIR}/{notebook.name}"
        files.append(File(src_uri, str(root), config.site_dir, config.use_directory_urls))
    return files
