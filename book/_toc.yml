format: jb-book
root: book/intro
chapters:
  - file: book/reconstruction
  - file: notebooks/01-model-and-lsq
  - file: notebooks/02-nonlinear-pendulum
  - file: notebooks/03-error-terms
  - file: notebooks/04-lsq-vs-kalman
  - file: notebooks/05-joint-estimator
  - file: notebooks/06-cost
  - file: book/references
