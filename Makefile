# Two commands set everything up on a fresh machine: `make book` and `make test`.
# Both create .venv from environment.txt (exact pins) when it is missing or stale.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# Kernels must draw inline (stored PNGs, book figures) whatever the caller's MPLBACKEND is.
NB_ENV := MPLBACKEND=module://matplotlib_inline.backend_inline
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]_*.ipynb))

PIP := $(BIN)/python -m pip --disable-pip-version-check
# Selection of the two halves of the tests (tests/conftest.py says which test is where).
UNIT_MARKS := not notebook and not slow
NOTEBOOK_MARKS := notebook or slow
# Both halves print their slowest 15 tests, so the next slow test is seen when it is added.
DURATIONS := --durations=15
# The notebook half and nbval on both cores (pytest-xdist): each test where it is idle, the
# tests of one xdist_group (a shared cluster or chapter run) on one worker, nbval's cells of one
# notebook on one worker in order (loadscope, as nbval's README says). PYTEST_WORKERS=0: serial.
PYTEST_WORKERS ?= 2
XDIST := -n $(PYTEST_WORKERS)
# The tests and the kernels they start: one BLAS thread per process, and numba's OpenMP
# threads sleep instead of spinning while they wait. The package's matrices are small (at most
# 20 x 20) and two workers share two cores, so a second BLAS thread, or an OpenMP thread
# spinning, only burns the core the other worker needs (measured under load, paired runs:
# chapter 9's designs in 0.47 of the CPU time with one BLAS thread, three unit-test files in
# 0.73 of the wall time; OMP_WAIT_POLICY=PASSIVE 0.82 of the wall time on the simulator's
# tests). simulate_batch still runs its threads. Results agree to rounding, which is all a
# test compares across runs (bits only between two code paths in one process).
TEST_ENV := OPENBLAS_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE MPLBACKEND=Agg

.PHONY: venv book check-book test unit notebook-tests nbval bench bench-smoke notebooks \
	sweep clean

venv: $(STAMP)

# The pins first, then the package itself in editable mode (pyproject.toml), built with the
# venv's own setuptools and wheel (pinned in environment.txt): no download, no .pth by hand.
# The notebooks' kernel (run in notebooks/) and the tests import the working tree.
# Last, the simulator's numba kernels are compiled into numba's cache beside the sources
# (about a minute of CPU, once per clone), so the first chapter or test does not pay it.
$(STAMP): environment.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet -r environment.txt
	$(PIP) install --quiet --no-build-isolation --no-deps -e .
	$(PIP) check
	rm -f $$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/jibcrane_repo.pth
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 > /dev/null
	$(BIN)/python -c 'from jibcrane_core.mathematics.simulate import compile_kernels; compile_kernels()'
	touch $(STAMP)

# Executes every notebook (jupyter-book, execute_notebooks: force) and builds _build/html;
# -W turns every Sphinx warning and notebook error into a failure. The local extension
# book/_ext/book_provenance.py puts the version (git describe), commit and build date in every
# page's footer and writes the source of the build to _build/html/jibcrane-book-source.tar.gz.
book: $(STAMP)
	$(NB_ENV) $(BIN)/jupyter-book build . --path-output . -W -n --keep-going

# Builds the book, then opens every page in headless Chromium (Debian's chromium, installed
# with apt-get when missing) and fails on MathJax errors, raw math delimiters, raw TeX in the
# text or in what the chapters generate, tables without a number and caption, lines/formulas/
# tables wider than the content column, figures shown below 75 % of their natural width and
# broken relative links (the source archive included); the defects are listed per page.
check-book: book
	$(BIN)/python tools/check_book.py _build/html

test: unit notebook-tests

# The package in-process (no papermill, kernel, browser or process cluster): under a minute.
unit: $(STAMP)
	$(TEST_ENV) $(BIN)/python -m pytest tests -q -p no:nbval -m "$(UNIT_MARKS)" $(DURATIONS)

# The papermill/jupyter/chromium/cluster tests, then nbval on every notebook.
notebook-tests: $(STAMP)
	$(TEST_ENV) $(BIN)/python -m pytest tests -q -p no:nbval -m "$(NOTEBOOK_MARKS)" \
	  $(XDIST) --dist loadgroup $(DURATIONS)
	$(MAKE) --no-print-directory nbval

# Re-executes each stored notebook and compares the cells marked # NBVAL_CHECK_OUTPUT.
nbval: $(STAMP)
	$(TEST_ENV) $(NB_ENV) $(BIN)/python -m pytest --nbval-lax --nbval-current-env -q -p no:cacheprovider \
	  $(XDIST) --dist loadscope $(NOTEBOOKS)

# Refresh the stored outputs of the notebooks (run after editing one).
notebooks: $(STAMP)
	cd notebooks && for nb in $(notdir $(NOTEBOOKS)); do \
	  $(NB_ENV) ../$(BIN)/papermill --cwd . -k python3 $$nb $$nb || exit 1; done

# Every benchmark at full size (minutes each); a crashing one fails the target.
BENCHMARKS := $(sort $(wildcard tests/benchmarks/bench_*.py))
bench: $(STAMP)
	for b in $(BENCHMARKS); do MPLBACKEND=Agg $(BIN)/python $$b || exit 1; done

# Every benchmark at a small size (--smoke, BENCH_SMOKE=1; the Monte Carlo of bench_studies
# and bench_cluster at 40 scenarios), a few minutes in all: they run.
bench-smoke: $(STAMP)
	for b in $(BENCHMARKS); do \
	  BENCH_SMOKE=1 MPLBACKEND=Agg $(BIN)/python $$b --smoke || exit 1; done

# make sweep SPEC=sweeps/<name>.yaml [SWEEP_ARGS="--workers 2 --scheduler tcp://host:8786"]
SPEC ?=
SWEEP_ARGS ?=
sweep: $(STAMP)
	@test -n "$(SPEC)" || { echo "usage: make sweep SPEC=sweeps/<name>.yaml [SWEEP_ARGS=...]"; exit 2; }
	$(BIN)/python -m jibcrane_core.workflow.sweep $(SPEC) $(SWEEP_ARGS)

clean:
	rm -rf _build notebooks/results
