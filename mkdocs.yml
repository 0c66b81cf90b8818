# Documentation of parallel_lqr. Build: mkdocs build --strict (writes site/).
site_name: parallel_lqr
site_description: Singularity-robust tangent-space LQR control of parallel robots, on Pinocchio
strict: true
hooks:
  - docs/hooks/sphinx_roles.py
  - docs/hooks/architecture.py
exclude_docs: |
  hooks/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - toc.follow

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      # code blocks of the guide are cut from examples/ (paths from the repository root)
      base_path: ["."]
      check_paths: true
      dedent_subsections: true
  - pymdownx.superfences

extra_css:
  - stylesheets/extra.css
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Define a new robot: guide-new-robot.md
  - Your robot from the command line: cli-new-robot.md
  - Description format: description-format.md
  - Commands: commands.md
  - The law in C: export.md
  - Campaigns: campaigns.md
  - Theory: theory.md
  - MuJoCo: mujoco.md
  - Architecture: architecture.md
  - Benchmarks: benchmarks.md
  - Results: results.md
  - API reference:
      - Overview: api/index.md
      - parallel_lqr.linalg: api/linalg.md
      - parallel_lqr.integration: api/integration.md
      - parallel_lqr.records: api/records.md
      - parallel_lqr.description: api/description.md
      - parallel_lqr.joints: api/joints.md
      - parallel_lqr.registry: api/registry.md
      - parallel_lqr.assembly: api/assembly.md
      - parallel_lqr.urdf: api/urdf.md
      - parallel_lqr.files: api/files.md
      - parallel_lqr.robot: api/robot.md
      - parallel_lqr.dynamics: api/dynamics.md
      - parallel_lqr.settle: api/settle.md
      - parallel_lqr.native: api/native.md
      - parallel_lqr.tangent: api/tangent.md
      - parallel_lqr.idle: api/idle.md
      - parallel_lqr.scale: api/scale.md
      - parallel_lqr.singularities: api/singularities.md
      - parallel_lqr.weights: api/weights.md
      - parallel_lqr.stabilizability: api/stabilizability.md
      - parallel_lqr.fixed_point: api/fixed_point.md
      - parallel_lqr.lqr: api/lqr.md
      - parallel_lqr.trajectory_lqr: api/trajectory_lqr.md
      - parallel_lqr.trajectory: api/trajectory.md
      - parallel_lqr.ct: api/ct.md
      - parallel_lqr.sensors: api/sensors.md
      - parallel_lqr.observability: api/observability.md
      - parallel_lqr.manifold_filter: api/manifold_filter.md
      - parallel_lqr.kalman: api/kalman.md
      - parallel_lqr.ekf: api/ekf.md
      - parallel_lqr.naive: api/naive.md
      - parallel_lqr.estimation: api/estimation.md
      - parallel_lqr.plant: api/plant.md
      - parallel_lqr.simulation: api/simulation.md
      - parallel_lqr.mujoco: api/mujoco.md
      - parallel_lqr.preload: api/preload.md
      - parallel_lqr.planning: api/planning.md
      - parallel_lqr.pushes: api/pushes.md
      - parallel_lqr.runs: api/runs.md
      - parallel_lqr.hold: api/hold.md
      - parallel_lqr.track: api/track.md
      - parallel_lqr.campaigns: api/campaigns.md
      - parallel_lqr.plotting: api/plotting.md
      - parallel_lqr.report: api/report.md
      - parallel_lqr.viewer: api/viewer.md
      - parallel_lqr.sdf: api/sdf.md
      - parallel_lqr.errors: api/errors.md
      - parallel_lqr.demo: api/demo.md
      - parallel_lqr.arguments: api/arguments.md
      - parallel_lqr.bench: api/bench.md
      - parallel_lqr.export: api/export.md
