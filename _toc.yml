# Table of contents (jupyter-book 1). Pages are book/NAME.py sources executed into book/NAME.ipynb.
format: jb-book
root: book/intro
chapters:
  - file: book/environments
  - file: book/discrete_spectra
  - file: book/cover_discrete
  - file: book/theory
  - file: book/fb_exact_sr
  - file: book/continuous_hyperparameters
  - file: book/continuous_returns
  - file: book/continuous_training
  - file: book/continuous_bellman
  - file: book/continuous_spectral
  - file: book/continuous_heatmaps
  - file: book/continuous_parallel
  - file: book/continuous_extra
  - file: book/continuous_coverage
  - file: book/continuous_cover
  - file: book/claims
  - file: book/rules
