site_name: semloco
site_description: Semantics-aware legged locomotion for the Unitree A1 (a reproduction of Yang et al., CoRL 2022)
docs_dir: docs
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Architecture: architecture.md
  - The env: env.md
  - Terrains and trails: terrains.md
  - How the world looks: looks.md
  - Fields and navigation: navigation.md
  - Controller: controller.md
  - Datasets: datasets.md
  - Training: learning.md
  - Benchmarks: benchmarks.md
  - Leaderboard: leaderboard.md
  - Why the robot fails: failures.md
  - Command-line JSON: cli.md
  - The real A1: real_robot.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
# A stored explain report links each failure's timeline figure; the figures are kept only where a
# page shows one (`semloco bench explain` draws them again from the stored records), so the
# reports themselves stay out of the site.
exclude_docs: |
  results/**/explain.md
  results/**/*.explain.md
