# The documentation site: python -m mkdocs build --strict (or serve), from the repository root
# (pip install -e ".[docs]"; the API reference reads the sources, it does not import them).
# strict: every warning is an error (a broken link or anchor, a missing snippet, an unresolved
# cross-reference, a docstring griffe cannot read).
site_name: redundant_toc
site_description: Time-optimal motion of kinematically redundant arms along Cartesian paths
docs_dir: docs
# the griffe extension of the API reference is code, not a page
exclude_docs: |
  hooks/
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy
    - search.highlight

extra_css:
  - stylesheets/extra.css

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      # README.md and CHANGELOG.md are included, not copied (docs/index.md, docs/changelog.md)
      base_path:
        - !relative $config_dir
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              # the docstrings' Sphinx roles (:func:`x`) and .. math:: blocks as Markdown
              - docs/hooks/sphinx_roles.py:SphinxRoles
            docstring_style: google
            docstring_options:
              # the package annotates its signatures, not its Args: entries; and a few entries
              # document several parameters at once ("q, qd: ..."): see docs/development.md
              warn_missing_types: false
              warn_unknown_params: false
            show_source: false
            members_order: source
            heading_level: 2
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_if_no_docstring: true
            filters: ["!^_"]

nav:
  - Getting started: index.md
  - Python API: python-api.md
  - Command line: cli.md
  - Problem files: problem-files.md
  - JSON outputs: json-outputs.md
  - Results & benchmarks:
      - Third-order limits on the Panda: results/third-order.md
      - Moving ends, re-timing, stops: results/moving-ends.md
      - Reference examples, Panda, multiple switching: results/reference.md
      - Robustness and convergence: results/accuracy.md
      - Speed against toppra: results/speed.md
      - Searching the redundancy: results/search.md
      - Obstacles and simulation: results/obstacles-simulation.md
  - How it works: how-it-works.md
  - Theory: theory.md
  - Obstacles: obstacles.md
  - Error catalogue: errors.md
  - API reference:
      - Public names (rt.*): reference/index.md
      - Robot model: reference/model.md
      - Paths: reference/paths.md
      - Redundancy and obstacles: reference/redundancy.md
      - Constraints: reference/constraints.md
      - Solver: reference/solver.md
      - Timing: reference/timing.md
      - Trajectory and stream: reference/trajectory.md
      - Re-timing: reference/retiming.md
      - Pipeline and problem files: reference/pipeline.md
      - Redundancy search: reference/search.md
      - Simulation: reference/simulation.md
      - Errors: reference/errors.md
  - Development: development.md
  - Changelog: changelog.md
