# jupyter-book 1.x configuration (https://jupyterbook.org/en/stable/customize/config.html)
title: "Spectral Alignment in FB Representations: a reproduction"
author: fb-core contributors
copyright: "2026"
only_build_toc_files: true
exclude_patterns:
  - ".*"
  - "_build"
  - ".venv"
  - "fb_core"
  - "tests"
  - "benchmarks"
  - "runs"
  - "docs"
  - "**.ipynb_checkpoints"
  - "README.md"
  - "CONTRIBUTING.md"
execute:
  # Notebooks are executed by papermill (`python cli.py figures`), never by the book build.
  execute_notebooks: "off"
html:
  use_repository_button: false
  use_issues_button: false
  home_page_in_navbar: true
launch_buttons:
  notebook_interface: classic
  thebe: false
  binderhub_url: ""
sphinx:
  # A local MathJax 3 (package sphinx-mathjax-offline, copied into _build/html/_static/mathjax):
  # the book typesets math offline, without a CDN.
  extra_extensions: ["sphinx-mathjax-offline"]
  config:
    html_show_copyright: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
