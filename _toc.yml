# Table of contents (jupyter-book 1). Pages are book/NAME.py sources executed into book/NAME.ipynb.
format: jb-book
root: book/intro
chapters:
  - file: book/environments
  - file: book/discrete_spectra
  - file: book/cover_discrete
  - file: book/theory
  - file: book/claims
