# The documentation book (docs/). MkDocs rather than mdBook: it installs from PyPI into the
# Python environment the project already makes (seconds, where building mdBook from source
# takes minutes on CI's 2 cores), and it is what the Python users of this field read. Built,
# with every internal link and image checked, by scripts/docs.sh (and so by .ci/run).
site_name: fireswarm
site_description: Multi-UAV wildfire-front tracking with federated deep reinforcement learning
docs_dir: docs
site_dir: target/book
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
markdown_extensions:
  - tables
  - toc:
      permalink: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - User guide:
      - Getting started: getting-started.md
      - Scenarios: scenarios.md
      - The fire front: fire.md
      - The environment: environment.md
      - Training: training.md
      - Federation: federation.md
      - Flower: flower.md
      - Python, Ray: python.md
      - Replay: replay.md
  - Reference:
      - Scenario keys: reference/scenario-keys.md
      - API documentation: api.md
  - Results:
      - Results: results.md
      - Fires never seen: results-wildfires.md
      - Fleet sizes: fleet-sizes.md
      - Faulty clients, mixed fleets: results-faults.md
      - Tuning log: tuning-log.md
      - Earlier recipes: results-history.md
  - Performance:
      - Performance: performance.md
      - How it got there: performance-history.md
  - Design choices: design-choices.md
