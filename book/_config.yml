# Jupyter Book 1.x (Sphinx) configuration. Built from the repository root:
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book -W -n --keep-going
title: "gyrograv: state estimation of a gyroscopic gravimeter"
author: gyrograv contributors
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [".venv", "notebooks/myst", "book/_build", "tests", "gyrograv", "book/gyrobook", ".ci", "README.md", "*.egg-info", "**/.ipynb_checkpoints", ".pytest_cache", ".hypothesis", "**/.pytest_cache", "**/.hypothesis", "build"]

execute:
  execute_notebooks: cache   # book/execute.py has executed them into the cache side by side (make book)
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
    gyrograv_moved: _ext      # references to a module's old (flat) path resolve to its new one
  extra_extensions:
    - sphinx-mathjax-offline   # the package installs under this hyphenated module name
    - sphinx.ext.autodoc       # book/api.md: the API reference, from the docstrings
    - sphinx.ext.napoleon      # their numpy-style Parameters/Returns/Attributes sections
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
    # The API reference (book/api.md). Signatures without annotations: the docstrings give the
    # types, in words ("array_like, (n,)", "tuple of str"), which napoleon sets as plain text
    # (no cross-reference to resolve); the Attributes of result types as a field list like the
    # Parameters, not as separate attribute entries.
    autodoc_typehints: none
    autodoc_member_order: bysource
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_preprocess_types: false
    napoleon_custom_sections: [["Attributes", "params_style"]]
    # Names the documented docstrings refer to that the API page does not document (helpers of
    # the modules, a private one): shown as code, not as links. Regexes (fullmatch), because
    # nitpick_ignore wants tuples and YAML gives lists.
    nitpick_ignore_regex:
      - ['py:func', 'lsq_operator|band_mean_standard_error|error_states|error_state_map|integrate_precession']
      - ['py:func', 'gyrograv\._validation\.time_grid']
      - ['py:data', 'gyrograv\.lsq\.MAX_CONDITION|SPIKE_SAMPLES_PER_PERIOD|ESCALATE_ALPHA']
