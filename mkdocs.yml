# The documentation site: `make docs` builds it strictly into site/ (a warning fails the build).
site_name: marine_formation
site_description: Gymnasium/PettingZoo environments of marine vessels in leader-follower formation, with the ESO+DSC expert
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocs-jupyter:
      execute: false
      include: ["notebooks/*.ipynb"]
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: null
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            extensions:
              - docs/griffe_roles.py:SphinxRoles

exclude_docs: |
  gen_pages.py
  griffe_roles.py
  */SUMMARY.md

nav:
  - Getting started: index.md
  - Environments: envs/
  - Scenario suite: scenarios.md
  - Obstacles and traffic: hazards.md
  - Controllers: controllers.md
  - Robust tuning: tuning.md
  - Reproduction: reproduction.md
  - Reproduction figures: reproduction-figures.md
  - Benchmark: benchmarks.md
  - Leaderboard: leaderboard.md
  - Learned baselines: learning.md
  - Datasets and imitation: datasets.md
  - Libraries and scale-out: libraries.md
  - Speed: speed.md
  - Extending: extending.md
  - Trust and safety: trust.md
  - Architecture: architecture.md
  - Notebooks: notebooks/
  - API reference: reference/
