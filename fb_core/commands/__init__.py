"""The CLI's sub-commands. Each module in ``COMMAND_MODULES`` has ``register(subparsers)``
that adds its parsers and sets ``func`` (called with the parsed namespace; returns an exit
code or None). Parsing stays here and in cli.py; the work is done by fb_core functions.
To add a command: write ``fb_core/commands/NAME.py`` with ``register`` and list it below."""

COMMAND_MODULES = [
    "fb_core.commands.envs",  # env show, env rollout, env bench
    "fb_core.commands.discrete",  # spectra, mdp export
    "fb_core.commands.book",  # figures, book
    "fb_core.commands.experiments",  # status, sweep, claims
    "fb_core.commands.train",  # train, train bench
    "fb_core.commands.results",  # results export, results import, results verify
    "fb_core.commands.readme",  # readme: the README's scorecard from the golden file
    "fb_core.commands.pilot",  # pilot: claim 12's image pilots, judged by their rule
]
