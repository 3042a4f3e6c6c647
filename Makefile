# gyrograv: the two commands of the README, and the environment they share.
#   make book   set up .venv if needed, remake chapter 7's stored studies if the code changed
#               (make studies), execute every notebook (side by side, into a jupyter-cache
#               that is reused while the library, environment and records are unchanged; it says
#               which notebooks it executed), write the HTML book
#   make test   set up .venv if needed; unit + property tests, nbval on every notebook (the one
#               execution of each per test run) and the book build of the outputs nbval verified
#               (no execution) with warnings as errors, side by side; then every built page opened
#               in headless Chromium (installed by .ci/ensure-chromium if missing)
#   make studies  make the Monte Carlo studies of chapters 4, 5 and 7 (and the unit tests' two coverage studies) that
#               are missing or were made by other code (book/gyrobook/stored.py; the chapters and
#               the tests refuse a stale one and check a few records)
#   make bench  the benchmark suite (tests/benchmarks): measured cost ratios, no assertions
#   make portability  the unit tests and nbval under other BLAS and SIMD kernels (see the README):
#               what a processor other than this one computes; never part of `make test`
#   make notebooks  after executing a notebook: strip its execution timestamps and rewrite its MyST
#               twin in notebooks/myst/ (tests/test_book.py fails until this is done)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
JB_OPTS := --toc book/_toc.yml --path-output book -W -n --keep-going
JB     := $(BIN)/jupyter-book build . --config book/_config.yml $(JB_OPTS)
# a build starts afresh, but keeps the jupyter-cache of executed notebooks
FRESH  := rm -rf book/_build/html book/_build/jupyter_execute book/_build/.doctrees
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: studies book book-stored book-browsed test venv lint unit unit-tests unit-browser nbval nbval-studies nbval-rest browser chromium bench notebooks portability clean

# uv (pinned in environment.txt, installed into the venv by Python 3.11's own pip, so that the venv
# needs no pip of its own: ensurepip costs 10 s) installs the pinned environment from its cache
# in seconds where pip takes a minute. It is not byte-compiled as a whole (uv's --compile-bytecode:
# 9,400 files, some 65 CPU-seconds, a third of them test suites nothing here imports): the recipes
# below write the bytecode of the modules they import as they import them (PYTHONDONTWRITEBYTECODE,
# which some images set, is unexported for them), and two processes import the modules that every
# test run and book build needs once, side by side, before anything runs in parallel (about 15
# CPU-seconds); a module imported later is compiled by the first process that imports it.
unexport PYTHONDONTWRITEBYTECODE
IMPORT := import importlib, sys; [importlib.import_module(m) for m in sys.argv[1:]]
WARM_A := numpy scipy.optimize scipy.linalg scipy.stats pandas matplotlib.pyplot matplotlib_inline.backend_inline \
          filterpy.kalman gyrograv.recordings.recording gyrograv.studies.departures gyrograv.cli.command
WARM_B := sympy mpmath IPython ipykernel.kernelapp nbclient nbval pytest hypothesis jupyter_cache sphinx myst_nb \
          jupyter_book.cli.main
$(STAMP): environment.txt pyproject.toml
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if v == (3, 11) else "gyrograv pins its environment for Python 3.11, found %d.%d (set PYTHON=...)" % v)'
	$(PYTHON) -m venv --without-pip $(VENV)
	$(PYTHON) -m pip --python $(BIN)/python install --quiet --disable-pip-version-check "$$(grep '^uv==' environment.txt)"
	$(BIN)/uv pip install --quiet --python $(BIN)/python -r environment.txt
	$(BIN)/uv pip install --quiet --python $(BIN)/python --no-deps --no-build-isolation -e .
	$(BIN)/python -c '$(IMPORT)' $(WARM_A) & a=$$!; $(BIN)/python -c '$(IMPORT)' $(WARM_B); b=$$?; wait $$a && test $$b = 0
	touch $(STAMP)

venv: $(STAMP)

# One BLAS thread per process: the notebooks' matrices are small, and the studies run in one
# process per core, which BLAS threads of their own would only oversubscribe. The notebooks are
# executed side by side into the jupyter-cache (book/execute.py), which the build then renders.
CACHE := book/_build/.jupyter_cache
book: $(STAMP) studies
	$(FRESH)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python book/execute.py $(CACHE) notebooks/*.ipynb
	OPENBLAS_NUM_THREADS=1 $(JB)
	@echo "The book is at file://$(CURDIR)/book/_build/html/index.html"

# Chapter 7's studies (several CPU-minutes) and the unit tests' coverage studies (one) are made once and
# stored with a digest of the code that made them; a no-op while they are up to date. make test never
# remakes them: a stale one fails it.
studies: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m gyrobook.stored

# The test command's book: nbval has executed every notebook and compared its outputs with the stored
# ones, so this build renders the stored outputs, with execution off (a copy of the configuration that
# differs in that one line, removed after the build) and still -W -n --keep-going.
STORED_CONFIG := book/_config.stored.yml
book-stored: $(STAMP)
	$(FRESH)
	sed 's/^  execute_notebooks: cache .*/  execute_notebooks: "off"   # written by make book-stored/' book/_config.yml > $(STORED_CONFIG)
	grep -q 'execute_notebooks: "off"' $(STORED_CONFIG)
	$(BIN)/jupyter-book build . --config $(STORED_CONFIG) $(JB_OPTS); status=$$?; rm -f $(STORED_CONFIG); exit $$status

chromium:
	.ci/ensure-chromium

lint: $(STAMP)
	$(BIN)/ruff check .

unit: $(STAMP) chromium lint unit-tests unit-browser

# the unit tests alone (make test runs lint and chromium first, so that they start at once), but for
# the tests of the browser check (some 16 CPU-seconds in Chromium), which make test runs on its other
# job slot, after the book build, to balance the two
unit-tests: $(STAMP)
	$(BIN)/python -m pytest tests gyrograv --ignore=tests/test_browser_check.py

unit-browser: $(STAMP) chromium
	$(BIN)/python -m pytest tests/test_browser_check.py


NBVAL := $(BIN)/python -m pytest --nbval --nbval-sanitize-with tests/nbval_sanitize.cfg -W default
nbval: $(STAMP)
	$(NBVAL) notebooks

# The test command's nbval in two halves of about equal cost that run side by side: the chapters of
# Monte Carlo studies and measured costs (4 to 7b), and the rest (the derivations, chapter 8, the
# scorecard).
NB_STUDIES := $(wildcard notebooks/0[4-7]*.ipynb)
nbval-studies: $(STAMP)
	$(NBVAL) $(NB_STUDIES)

nbval-rest: $(STAMP)
	$(NBVAL) $(filter-out $(NB_STUDIES),$(wildcard notebooks/*.ipynb))

browser: $(STAMP) chromium
	$(BIN)/python tests/browser_check.py book/_build/html

notebooks: $(STAMP)
	$(BIN)/python -m gyrobook.book notebooks/*.ipynb

bench: $(STAMP)
	$(BIN)/python tests/benchmarks/run.py

# The unit tests, nbval (the one execution of every notebook, in two halves) and the book build of
# the stored outputs are independent: they run side by side on the two cores, each on one BLAS
# thread (--output-sync keeps each one's log in one piece). The unit tests are the longest job (one
# pytest process: split in two, each half pays the collection and the imports again), so they start
# first, on one core, and the rest follow one another on the other (the tests of the browser check
# last); more jobs than cores only slow each other (measured: five at once took more CPU and no less
# time). The browser check of the book needs only the built book, so it follows the book build.
# The set-up and Chromium's install (.ci/ensure-chromium: apt-get on a machine without it, as CI's
# are) wait on different things (uv's cache, the package mirror), so they run side by side first.
test:
	$(MAKE) --no-print-directory -j2 --output-sync=target venv chromium
	$(MAKE) --no-print-directory lint
	OPENBLAS_NUM_THREADS=1 $(MAKE) --no-print-directory -j2 --output-sync=target unit-tests nbval-studies nbval-rest book-browsed unit-browser

book-browsed: book-stored chromium
	$(BIN)/python tests/browser_check.py book/_build/html

# Another processor, simulated: OpenBLAS's other kernels (OPENBLAS_CORETYPE) and numpy without its
# dispatched SIMD groups (NPY_DISABLE_CPU_FEATURES), each variant running the unit tests and nbval as
# the test command does. Only kernels this processor can run are tried (AVX-512 ones where it has it).
portability: $(STAMP)
	$(BIN)/python tests/portability.py

clean:
	rm -rf book/_build .pytest_cache
