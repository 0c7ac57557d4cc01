# The documentation site: `mkdocs build` writes it to site/ (the README's sections, the architecture, the
# assumptions, the findings and an API reference generated from the docstrings by mkdocstrings).
site_name: assc_verify
site_description: A published robot-control paper checked model by model, equation by equation, claim by claim
docs_dir: docs
site_dir: site
exclude_docs: |
  examples/
  findings.json
  _hooks.py
hooks:
  - docs/_hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocs-jupyter:
      execute: !ENV [ASSC_DOCS_EXECUTE, false]
      include_source: true
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Architecture: architecture.md
  - Assumptions: assumptions.md
  - Findings: findings.md
  - Notebooks:
      - Model cross-check: notebooks/01_model_crosscheck.ipynb
      - Parameter validation: notebooks/02_parameter_validation.ipynb
      - The paper's simulation: notebooks/03_paper_simulation.ipynb
      - Stability analysis: notebooks/04_stability_analysis.ipynb
      - Reference trajectory: notebooks/05_reference_trajectory.ipynb
      - Robustness: notebooks/06_robustness.ipynb
      - Experiment: notebooks/07_experiment.ipynb
      - Other robots: notebooks/08_other_robots.ipynb
      - Your own controller: notebooks/09_your_own_controller.ipynb
  - API reference:
      - The robot and its plug-ins: api/robot.md
      - Dynamics models: api/dynamics.md
      - Simulation: api/simulation.md
      - The closed loop: api/closed_loop.md
      - Stability: api/stability.md
      - Certified bounds: api/certify.md
      - The claims: api/claims.md
      - The report: api/report.md
      - The pytest plugin: api/testing.md
