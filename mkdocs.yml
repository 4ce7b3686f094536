# The documentation site: `mkdocs build --strict` (tests/test_docs_site.py builds it, warnings as errors).
# A page added to docs/ needs one line under `nav:` (a page left out of it fails the strict build).
site_name: frictionwrench
site_description: Contact forces a snake robot applies to an object it pushes, with bounded wheel friction
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false            # no web fonts: the site works offline
  features:
    - navigation.sections
    - content.code.copy

# benchmarks/results (docs/results links to it): the pages link the tables they quote, not the nav
not_in_nav: |
  /results/*

validation:
  omitted_files: warn
  not_found: warn
  anchors: warn
  absolute_links: warn
  unrecognized_links: warn

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true

plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorials/*.ipynb"]
      # the committed notebooks have no outputs: the build runs them (the tests run them first and
      # build from the executed copies with FRICTIONWRENCH_DOCS_EXECUTE=false)
      execute: !ENV [FRICTIONWRENCH_DOCS_EXECUTE, true]
      allow_errors: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: false
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - The model: model.md
  - Explore a posture: explore.md
  - Using frictionwrench:
      - The command line: cli.md
      - Problem files: problem_files.md
      - How the numbers are computed: algorithms.md
      - Box-LCP solvers: solvers.md
      - Wrench sets: wrench_sets.md
      - Friction continuation: continuation.md
      - Reproducing the paper: reproduce.md
      - Large studies and Dask: studies.md
  - Beyond the paper:
      - Contacts with friction, obstacles: contacts.md
      - Ground friction as cone programs: socp.md
      - Friction-contact problems (2-D, 3-D): friction_contact.md
      - Simulation of the push: simulation.md
  - Developing: developing.md
  - Tutorials:
      - The paper step by step: tutorials/paper.ipynb
      - Your own robot: tutorials/own_robot.ipynb
      - Friction: tutorials/friction.ipynb
      - Wrench sets: tutorials/wrench_sets.ipynb
      - Friction-contact solvers on Siconos' problems: tutorials/fc2d_siconos.ipynb
      - A large study on Dask: tutorials/dask_study.ipynb
      - The explorer in a notebook: tutorials/explore_widget.ipynb
  - API reference:
      - api/index.md
      - Model and problems: api/model.md
      - Contact forces and solvers: api/contact.md
      - Maxima and friction: api/metrics.md
      - Wrench sets: api/wrenchsets.md
      - Studies: api/studies.md
      - URDF: api/urdf.md
      - The explorer: api/explore.md
