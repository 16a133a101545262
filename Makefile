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

# TEST_JOBS=2 (the default): the suite on two pytest-xdist workers, the book's module (one xdist group: it
# imports the reduced bundle, retrains its covering sample and executes every notebook) on one, everything
# else beside it on the other; TEST_JOBS=0 runs it in one process. Since the book's module stopped training
# the reduced rung (issue 42), one process left a core idle for most of the suite (1.3 cores busy on
# average); when it trained the rung, two workers were slower (docs/timings.md has both measurements)
TEST_JOBS ?= 2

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
