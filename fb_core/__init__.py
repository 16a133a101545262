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
