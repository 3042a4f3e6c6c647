# Jupyter Book 1.x (Sphinx) configuration. Built from the repository root:
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book -W -n --keep-going
title: "gyrograv: state estimation of a gyroscopic gravimeter"
author: gyrograv contributors
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [".venv", "book/_build", "tests", "gyrograv", ".ci", "README.md", "*.egg-info", "**/.ipynb_checkpoints", ".pytest_cache", ".hypothesis", "**/.pytest_cache", "**/.hypothesis", "build"]

execute:
  execute_notebooks: force   # every notebook runs at every build
  timeout: 900
  allow_errors: false
  stderr_output: error

parse:
  myst_enable_extensions: [amsmath, dollarmath, colon_fence, deflist]

bibtex_bibfiles:
  - book/references.bib

latex:
  latex_documents:
    targetname: gyrograv.tex

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  colab_url: ""
  thebe: false

repository:
  url: ""

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: false
  use_multitoc_numbering: false

sphinx:
  local_extensions:
    gyrograv_bibstyle: _ext   # relative to this file
  extra_extensions:
    - sphinx-mathjax-offline   # the package installs under this hyphenated module name
  config:
    nb_execution_show_tb: true
    nb_merge_streams: true
    nb_render_markdown_format: myst   # Markdown outputs (the scorecard) may cross-reference sections
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_show_sourcelink: false
    html_static_path: ["book/_static"]
    html_css_files: ["gyrograv.css"]
    bibtex_reference_style: author_year
    bibtex_default_style: gyrograv       # author-year labels in the list too (book/_ext)
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
