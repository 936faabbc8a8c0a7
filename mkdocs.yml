site_name: insertctl
site_description: Contact-rich insertion (peg-in-hole) experiments in simulation, beside three papers.
docs_dir: docs
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
hooks:
  - docs/hooks/build.py
markdown_extensions:
  - tables
  - attr_list
  - admonition
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The papers:
      - Compliant-hand paper: papers/compliant-hand.md
      - Tactile paper: papers/tactile.md
      - Collaborative paper: papers/collaborative.md
      - Fidelity scoreboard: papers/fidelity.md
  - The simulation: simulation.md
  - Gymnasium environments: environments.md
  - Speed: speed.md
  - Reliability: reliability.md
  - On many machines: ray.md
  - How-tos:
      - Add an object: howto/add-object.md
      - Add a hand: howto/add-hand.md
      - Add a controller: howto/add-controller.md
      - Add an episode kind: howto/add-episode-kind.md
  - Reference:
      - Recipe settings: reference/recipe.md
      - Objects: reference/objects.md
      - Code layout: reference/code-layout.md
  - Changelog: changelog.md
