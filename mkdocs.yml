site_name: Elastic dual-trolley crane FMUs
site_description: The elastic dual-trolley overhead crane of Yao et al. (2021) as FMI 2.0 and 3.0 co-simulation FMUs
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model: model.md
  - Verification: verification.md
  - The FMUs: fmus.md
  - Variables: variables.md
  - Control: control.md
  - The paper's scenarios: scenarios.md
  - Sweeps on Dask: sweeps.md
  - The industrial crane: industrial.md
  - Performance: performance.md
  - Architecture: architecture.md
  - Python API: api.md
hooks:
  - docs/hooks.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.details
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            docstring_style: google
            show_root_heading: true
            heading_level: 2
            members_order: source
exclude_docs: |
  *.py
  __pycache__/
