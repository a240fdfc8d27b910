site_name: puma-env
site_description: >-
  A planar PUMA 560 in MuJoCo: the TU Berlin robotics lab's kinematics, trajectories and
  controllers, a Gymnasium tracking env, and SAC and PPO policies scored on the same task.
docs_dir: docs
site_dir: build/site
strict: true
exclude_docs: |
  /hooks.py
  /results/**/*.md
  /results/*.md

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The lab, step by step: lab.md
  - The environment: environment.md
  - Controllers: controllers.md
  - Training: training.md
  - Benchmark your controller: benchmark-your-controller.md
  - The course simulator: course-simulator.md
  - Results: results.md
  - Speed: speed.md
  - Reference:
      - The env: reference/env.md
      - Controllers: reference/controllers.md
      - Trajectories: reference/trajectories.md
      - Kinematics and model: reference/kinematics.md
      - Command lines: reference/cli.md
      - The plant's parameters: provenance.md

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_", "^__call__$"]
            merge_init_into_class: true
            show_signature_annotations: true
            signature_crossrefs: true
            separate_signature: true
            show_symbol_type_heading: true

markdown_extensions:
  - admonition
  - tables
  - attr_list
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
