# The documentation site: `make docs` builds it into site/ (mkdocs build --strict);
# tests/test_docs_site.py builds it in every `make test`.
site_name: rotorlab
site_description: Modelling, control and simulation of conventional and tilt-rotor quadrotors
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/_hooks/generated_pages.py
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
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Install: install.md
  - Quick start: quickstart.md
  - Scenario file reference: scenario-keys.md
  - Conventions: conventions.md
  - Equations: equations.md
  - Errata: errata.md
  - Controllers and allocation: controllers.md
  - Constrained allocation: allocation.md
  - Wind, drag and disturbances: disturbances.md
  - Trim and linear models: linear.md
  - Extending: extending.md
  - Monte Carlo and sweeps: montecarlo.md
  - Gymnasium environments: envs.md
  - Results: results.md
  - Performance: performance.md
  - Examples: examples.md
  - API reference: api.md
