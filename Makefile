# Two commands on a fresh machine: `make book` (every figure on the reduced profile + the HTML
# book) and `make test` (the whole test suite). Both create .venv from environment.lock first
# and install the missing system packages (Debian's chromium, EGL/OSMesa) when they can (root
# and apt-get); where they cannot, one line says what is missing and how to install it.
VENV    ?= .venv
PY      := $(VENV)/bin/python
PROFILE ?= reduced
export PYTHONPATH := $(CURDIR)

.PHONY: venv book figures test bench lock sysdeps sysdeps-auto clean

$(VENV)/.installed: environment.lock
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.lock
	touch $@

venv: $(VENV)/.installed

# System packages (headless Chromium for the browser test, EGL/OSMesa for MuJoCo rendering, Slurm
# and munge for tests/test_slurm.py);
# installs only what is missing. Needs root and Debian's apt.
sysdeps:
	bash .ci/sysdeps

# The same, as a step of `make test` and `make book`: never fails, says what it cannot install.
sysdeps-auto:
	@bash .ci/sysdeps --auto

figures: venv
	$(PY) cli.py figures --profile $(PROFILE)

book: venv sysdeps-auto
	$(PY) cli.py book --profile $(PROFILE)

# TEST_JOBS=0 (the default): the suite in one process, the book's module first. TEST_JOBS=2 runs it on
# two pytest-xdist workers, the book's module (it retrains a covering sample of the reduced bundle) on one and everything
# else beside it. The suite is CPU-bound: from a fresh clone on the 2-core AVX-512 AMD EPYC of
# 2026-12-21, one process took 26 min 2 s (39.6 CPU-minutes) and two workers 29 min 19 s (49.9: the
# tests beside the training slow it more than they gain; 632 of 632 passed there)
TEST_JOBS ?= 0

test: venv sysdeps-auto
	$(PY) -m pytest -n $(TEST_JOBS) --dist loadgroup --durations=25

bench: venv
	for b in benchmarks/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

lock:
	rm -rf .lockvenv && python3 -m venv .lockvenv
	.lockvenv/bin/pip install --quiet --disable-pip-version-check .
	.lockvenv/bin/pip freeze --exclude-editable | grep -v '^fb-core' \
	  | sed 's/^torch==2.13.0+cpu$$/torch==2.13.0/' > .lock.body
	(sed -n '1,/^# ---$$/p' environment.lock; cat .lock.body) > environment.lock.new
	mv environment.lock.new environment.lock && rm -rf .lockvenv .lock.body

clean:
	rm -rf _build book/*.ipynb book/data
