# The documentation site: `mkdocs build --strict` (tests/integration/test_docs.py builds it so).
# docs/ is the docs_dir: the existing documents stay where the code's docstrings cite them.
# The build is offline: no plugin here fetches anything (material's fonts are off; MathJax is
# only referenced by the pages, for the reader's browser, never loaded at build time).
site_name: enginemount
site_description: Engine vibration on nonlinear hydraulic engine mounts, through a 13-DOF full-vehicle model.
docs_dir: docs
site_dir: site
strict: true

# docs/hooks/ holds the build's own Python, not pages.
exclude_docs: |
  hooks/
  __pycache__/

hooks:
  - docs/hooks/reference.py
  - docs/hooks/api.py

theme:
  name: material
  font: false  # no Google Fonts: the site reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper's study: paper-study.md
  - Mount design: mount-design.md
  - The model and its equations:
      - The model: model.md
      - Equations at a glance: equations.md
      - The hydraulic mount: hydraulic-mount.md
      - The full vehicle: full-vehicle.md
      - Where the numbers come from: parameters.md
  - Periodic orbits: periodic-orbits.md
  - Studies:
      - Design studies: studies.md
      - Sensitivity and optimisation: design-studies-analysis.md
  - Performance: performance.md
  - Testing: testing.md
  - Architecture: architecture.md
  - Reference:
      - Parameter files: parameter-reference.md
      - Command line: cli.md
      - Python API: api.md

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details
  - pymdownx.arithmatex:
      generic: true
  - mkdocs-click

# MathJax for the reader's browser (a script tag in every page; nothing is fetched by the build).
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_signature_annotations: true
            separate_signature: true
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true

validation:
  # Every link between pages and every anchor is checked (warnings, errors under --strict).
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
