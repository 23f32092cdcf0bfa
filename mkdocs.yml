site_name: cpm3prc
site_description: >-
  Analytical design and optimisation of the 3-PRC compliant parallel micromanipulator
  of Li & Xu, J Intell Robot Syst 55:377-402 (2009)
docs_dir: docs
strict: true

theme:
  name: material
  # No web fonts: the site must read the same offline (system fonts instead of Google Fonts).
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - "Tutorial: design a new stage": tutorial.md
  - Parameters: parameters.md
  - Errors: errors.md
  - Theory:
      - Flexure hinge: theory/flexure.md
      - Kinematics: theory/kinematics.md
      - Parasitic motion: theory/parasitic.md
      - Workspace: theory/workspace.md
      - Statics: theory/statics.md
      - Dynamics: theory/dynamics.md
      - Hinge models: theory/hinges.md
      - Stage compliance model: theory/stage.md
      - Parametric geometry and mobility: theory/geometry.md
  - Mass model: mass_model.md
  - CAD export (STEP, DXF): cad.md
  - 3D finite-element model: fe3d.md
  - Fields for ParaView, 3D views: fields.md
  - Optimisation: optimisation.md
  - Robust design under tolerances: robust.md
  - Performance: performance.md
  - "Section 3: why the stage looks the way it does": section3.md
  - Validation: validation.md
  - API reference:
      - Overview: api/index.md
      - Parameters, catalogues and errors: api/parameters.md
      - The paper's models: api/models.md
      - Solid: api/solid.md
      - Compliance: api/compliance.md
      - FEM: api/fem.md
      - Design: api/design.md
      - Reproduce, plots, reports and CLI: api/reproduce.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

# The \( \) and \[ \] that arithmatex (generic) writes are typeset at build time as MathML
# by docs/hooks/offline_math.py (latex2mathml): no script, no CDN, pages read offline.
hooks:
  - docs/hooks/offline_math.py

extra_css:
  - stylesheets/math.css

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            # The docstrings use Sphinx markup (:func:, :math:, .. math::, ==== tables), shown
            # verbatim by mkdocstrings; this griffe extension rewrites it as Markdown.
            extensions:
              - docs/hooks/rst_docstrings.py:RstDocstrings
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: false

exclude_docs: |
  hooks/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
