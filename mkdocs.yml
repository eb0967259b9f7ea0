site_name: nucdeform
site_description: Mechanics of the cell nucleus squeezed by actin (Fabrikant et al., Biophys J 2013)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
nav:
  - The science: index.md
  - Tutorial: tutorial.md
  - The commands: usage.md
  - The Python API: api.md
  - Any cell: robustness.md
  - The segregated method: segregated.md
  - The engulfment path: path.md
  - What fills the nucleus: interiors.md
  - The time course of engulfment: kinetics.md
  - Other assays: assays.md
  - A population of cells: population.md
  - Errors, ranges and faults: errors.md
  - How it works: how-it-works.md
  - Status and performance: status.md
  - Reference:
      - nucdeform (API): reference/api.md
      - Parameters: reference/parameters.md
      - Quantities: reference/quantities.md
      - Reading and writing: reference/io.md
      - Model: reference/model.md
      - Mechanics: reference/mechanics.md
      - Orchestration: reference/orchestration.md
      - Verification: reference/verification.md
      - Kinetics: reference/kinetics.md
      - Imaging: reference/imaging.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
exclude_docs: |
  hooks.py
