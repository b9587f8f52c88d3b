# The documentation site: `make docs` builds it into site/ with warnings as errors.
site_name: rfseek
site_description: Find a Rayleigh-fading radio source with an indoor UAV.
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false # pages are NAME.html: site/ browses from disk (file://) too
# The hooks are Python for mkdocs, not pages.
exclude_docs: |
  hooks/

theme:
  name: material
  font: false # system fonts: the site loads nothing from Google Fonts
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: { icon: material/weather-night, name: Dark mode }
    - scheme: slate
      toggle: { icon: material/weather-sunny, name: Light mode }

nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Tutorial: examples/quickstart.ipynb
  - The model: model.md
  # One page per `rfseek` command, generated from the Typer app (docs/hooks/cli_pages.py)
  # after this index: new commands appear without an edit here.
  - Commands:
      - commands/index.md
  - Results: results.md
  - Figures: figures.md
  - Safety: safety.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - rfseek: api/rfseek.md
      - Agents: api/agents.md
      - Engine: api/engine.md
      - Environments: api/envs.md
      - Experiments: api/experiments.md

hooks:
  - docs/hooks/cli_pages.py
  - docs/hooks/readme_sections.py
  - docs/hooks/github_markdown.py # after readme_sections: also on the README sections
  - docs/hooks/notebooks.py

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            members_order: source
            filters: public # a module's __all__, else its names without a leading _
            heading_level: 2
  # Notebooks (examples/*.ipynb, added to the site by docs/hooks/notebooks.py as the pages
  # examples/NAME.html) are rendered as they were saved: the test suite executes them, the build
  # does not. A notebook enters the nav with a line such as
  # `- Tutorial: examples/quickstart.ipynb`.
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false
      cache: false
      include_source: true

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

# MathJax renders pymdownx.arithmatex's math in the browser (fetched when a page is viewed;
# the build itself fetches nothing).
extra_css:
  - stylesheets/extra.css

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
