# The documentation site: the guides in docs/ and an API reference built from the docstrings
# (mkdocstrings, static analysis of python/navinterp; the extension's API from _core.pyi).
# Offline: the built-in theme with highlight.js off (it would load from a CDN), no plugin that
# fetches anything. Checked by scripts/test.sh: python -m mkdocs build --strict -d <temp dir>.
site_name: navinterp
site_description: Path reconstruction from IMU data and position fixes
docs_dir: docs
strict: true

theme:
  name: mkdocs
  highlightjs: false
  navigation_depth: 3

nav:
  - Home: index.md
  - Guides:
      - File formats: formats.md
      - Simulator: simulator.md
      - Calibration: calibration.md
      - Attitude: attitude.md
      - Navigation filter and smoother: navigation_filter.md
      - Walkers (pdr): walkers.md
      - Animal tags: animals.md
      - Uncertainty: uncertainty.md
      - Exports and report: report.md
      - Many recordings (batch): batch.md
  - API reference:
      - Top level: api/index.md
      - Data model: api/model.md
      - Methods and options: api/methods.md
      - Attitude: api/attitude.md
      - Readers and export: api/readers.md
      - Rust extension (_core): api/core.md

markdown_extensions:
  - toc:
      permalink: true
  - admonition

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            show_if_no_docstring: false
            merge_init_into_class: true
