# gyrograv: the two commands of the README, and the environment they share.
#   make book   set up .venv if needed, execute every notebook, write the HTML book
#   make test   set up .venv if needed; unit + property tests, nbval on every notebook and the
#               book build with warnings as errors, side by side; then every built page opened
#               in headless Chromium (installed by .ci/ensure-chromium if missing)
#   make bench  the benchmark suite (tests/benchmarks): measured cost ratios, no assertions
#   make notebooks  after executing a notebook: strip its execution timestamps and rewrite its MyST
#               twin in notebooks/myst/ (tests/test_book.py fails until this is done)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
JB     := $(BIN)/jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book -W -n --keep-going
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: book test venv lint unit nbval browser chromium bench notebooks clean

# pip byte-compiles what it installs one file at a time (20 s of the set-up here); compileall does
# the same work on every core.
$(STAMP): environment.txt pyproject.toml
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if v == (3, 11) else "gyrograv pins its environment for Python 3.11, found %d.%d (set PYTHON=...)" % v)'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile -r environment.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile --no-deps --no-build-isolation -e .
	$(BIN)/python -m compileall -q -j 0 $(VENV)/lib > /dev/null || true  # as pip, ignore files that do not compile
	touch $(STAMP)

venv: $(STAMP)

# One BLAS thread per process: the notebooks' matrices are small, and chapter 7 runs its study in one
# process per core, which BLAS threads of their own would only oversubscribe.
book: $(STAMP)
	rm -rf book/_build
	OPENBLAS_NUM_THREADS=1 $(JB)
	@echo "The book is at file://$(CURDIR)/book/_build/html/index.html"

chromium:
	.ci/ensure-chromium

lint: $(STAMP)
	$(BIN)/ruff check .

unit: $(STAMP) chromium lint
	$(BIN)/python -m pytest tests

nbval: $(STAMP)
	$(BIN)/python -m pytest --nbval notebooks --nbval-sanitize-with tests/nbval_sanitize.cfg -W default

browser: $(STAMP) chromium
	$(BIN)/python tests/browser_check.py book/_build/html

notebooks: $(STAMP)
	$(BIN)/python -m gyrograv.book notebooks/*.ipynb

bench: $(STAMP)
	$(BIN)/python tests/benchmarks/run.py

# The unit tests, nbval and the book build (which executes every notebook again) are
# independent: they run side by side, each on one BLAS thread so that two cores are not
# oversubscribed (--output-sync keeps each one's log in one piece); the browser check needs
# the built book, so it runs after.
test: $(STAMP) chromium
	OPENBLAS_NUM_THREADS=1 $(MAKE) --no-print-directory -j3 --output-sync=target unit nbval book
	$(MAKE) --no-print-directory browser

clean:
	rm -rf book/_build .pytest_cache
