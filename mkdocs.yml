site_name: shockopt
site_description: Optimal-control design of the throttle core shaft of a hydraulic shock wave simulator
docs_dir: docs
site_dir: site
strict: true
nav:
  - Home: index.md
  - User guide:
      - Problem files: problem-files.md
      - Commands: commands.md
      - The report: report.md
      - From test shots to a corrected part: calibrate.md
      - "The test campaign: judge, learn, plan": campaign.md
      - Tolerance analysis: tolerance.md
      - Parameter studies and findings: studies.md
      - Python: python.md
  - Model:
      - The model and its adequacy: model.md
      - Verification: verification.md
  - Solver:
      - Solver decisions: solver-decisions.md
      - Speed: speed.md
  - Development: development.md
  - API reference: api.md
exclude_docs: |
  results/**/*.md
  results/**/*.csv
  results/**/*.json
  results/**/*.html
  results/**/*.pdf
  results/**/*.dxf
  results/**/*.yaml
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
markdown_extensions:
  - tables
  - toc:
      permalink: true
