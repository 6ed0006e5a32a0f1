# The documentation site: .venv/bin/mkdocs serve (or build --strict; tests/test_docs_site.py
# builds it). The pages are under docs/; docs/studies.md and docs/settings.md are generated
# (scripts/docs_reference.py), the API reference pages read the docstrings (mkdocstrings).
site_name: bogie-lab
site_description: Nonlinear lateral dynamics of railway bogies
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false  # the system's fonts: the site loads nothing from elsewhere
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model:
      - Equations, names, units: model.md
      - The views: figures.md
  - Studies and settings:
      - Studies: studies.md
      - Settings: settings.md
      - The command line: cli.md
  - Python and the client: python.md
  - The service and deployment: service.md
  - Performance: performance.md
  - Validation:
      - Validation report: validation.md
      - Special points: special-points.md
  - Development: development.md
  - API reference:
      - Studies: api/studies.md
      - Formats: api/formats.md
      - Client: api/client.md
      - Parameters: api/params.md

validation:
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_root_heading: true
            show_source: false
            merge_init_into_class: true
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            docstring_section_style: list
            heading_level: 3
