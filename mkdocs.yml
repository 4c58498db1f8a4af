# The documentation site: `pip install '.[docs]' && mkdocs build --strict` (no network:
# the theme's web fonts are off, the search index is built locally).  .ci/run builds it.
site_name: casadi_pm
site_description: Optimum kinematic design of parallel manipulators with CasADi and IPOPT
docs_dir: docs
site_dir: build/site
strict: true
use_directory_urls: false
exclude_docs: |
  *.py
theme:
  name: material
  font: false
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 2
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to:
      - Workspaces: howto/workspace.md
      - Constraints: howto/constraints.md
      - Families and features: howto/families.md
      - Tolerances and calibration: howto/tolerances.md
      - Precision under load: howto/loads.md
      - Global search on Dask: howto/search.md
      - Pareto fronts: howto/pareto.md
      - Exports and outputs: howto/exports.md
  - Reference:
      - Command line: reference/cli.md
      - Problem file: reference/problem-file.md
      - Python API: reference/api.md
  - Method: method.md
  - Internals:
      - Layers: internals/layers.md
      - Evaluation and performance: internals/performance.md
      - Caches: internals/caches.md
  - Changelog: changelog.md
hooks:
  - docs/hooks.py
