# The documentation site: the pages of docs/ and an API reference drawn from the
# docstrings (mkdocstrings). `pip install -e ".[docs]"`, then `mkdocs serve`; CI runs
# `mkdocs build --strict` into a temporary folder (.ci/run). The pages stay plain
# Markdown that GitHub shows as well.
site_name: cotransport
site_description: >-
  Cooperative transport by multiple mobile robots with real-time task assignment
  (Miyata et al., IEEE T-RA 2002)
docs_dir: docs
site_dir: site
# The generators beside the pages they write are not pages.
exclude_docs: |
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.highlight
  - pymdownx.superfences
  # docs/changelog.md includes the repository's CHANGELOG.md (Keep a Changelog).
  - pymdownx.snippets: {base_path: ["."], check_paths: true}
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
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
validation:
  # Links between pages (relative .md links, which GitHub follows too) and their anchors
  # are checked, and --strict fails on a broken one. Files outside docs/ (the README,
  # src/, configs/) are named in backticks, not linked: they are not part of the site.
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: info
nav:
  - Home: index.md
  - Using it:
      - Scenario files: scenarios.md
      - Sweep files: sweeps.md
      - Gallery: gallery.md
      - The trace: trace.md
      - Assigners: assigners.md
      - Task plugins: plugins.md
  - The paper:
      - Reproduction: reproduction.md
      - Decisions: decisions.md
      - Symbols: symbols.md
      - Imperfections: imperfections.md
  - Measurements:
      - Robustness: robustness.md
      - Performance: performance.md
      - Throughput and team size: scale.md
  - Changelog: changelog.md
  - API reference:
      - api/index.md
      - Scenarios and parameters: api/scenarios.md
      - Running: api/running.md
      - Figures: api/viz.md
      - Studies and worlds: api/studies.md
      - The planner: api/planner.md
      - The simulated world: api/world.md
