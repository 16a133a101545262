"""fb_core: the library behind the reproduction of "temporal abstraction and the spectra of
Forward-Backward representations".

Sub-packages (arrows point down the list only):
    maps         the maze layouts, shared by the discrete and the continuous tasks
    discrete     gridworld MDPs, action repetition, exact SR, spectra, theory bounds
    envs         the batched torch point maze, action repeat, RBF/pixels, OGBench reference
    fb           FB networks, losses, agent, replay buffer
    train        population trainer, evaluation, diagnostics, checkpoints
    experiments  profiles, figure -> runs declarations, run store, executors
    analysis     tables and statistics from the run store, claims
    plots        one function per paper figure
    commands     the CLI's sub-commands (cli.py only parses and dispatches)
"""

__version__ = "0.1.0"

import os as _os
import platform as _platform

#: Same seed, same numbers, whatever the plan (CONFIG_VERSION 3; tests/test_train.py): ATen's
#: vectorised CPU kernels (sums, means, norms, elementwise maps) block their work by the vector
#: width, and with AVX-512 a population member's reductions then depend on the population's size
#: (the last bits of a member trained in a population of 2 differ from the same run alone, measured
#: on an AMD EPYC with AVX-512). The AVX2 kernels give plan-independent numbers on the x86 CPUs
#: this project runs on, so they are the default on x86 (set before torch runs a kernel: ATen reads
#: it on first use). Matrix products (MKL) are unaffected. ``ATEN_CPU_CAPABILITY=avx512`` in the
#: environment overrides it, at the cost of that guarantee.
if _platform.machine().lower() in ("x86_64", "amd64"):
    _os.environ.setdefault("ATEN_CPU_CAPABILITY", "avx2")
#: torch's inductor caches compiled kernels without the ATen capability in its key: a kernel
#: compiled under AVX-512 and loaded under AVX2 fails ("tuple args required"). One cache folder per
#: capability keeps them apart (TORCHINDUCTOR_CACHE_DIR in the environment overrides it).
if "ATEN_CPU_CAPABILITY" in _os.environ:
    import getpass as _getpass
    import tempfile as _tempfile

    try:
        _user = _getpass.getuser()
    except Exception:  # no user name (a container without one)
        _user = "user"
    _os.environ.setdefault(
        "TORCHINDUCTOR_CACHE_DIR",
        _os.path.join(
            _tempfile.gettempdir(), f"torchinductor_{_user}_aten-{_os.environ['ATEN_CPU_CAPABILITY'].lower()}"
        ),
    )
