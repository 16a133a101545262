"""Population trainer for FB agents: configuration, training loop, evaluation, diagnostics,
checkpoints and loading helpers. The experiments layer uses only `train_runs` (api.py)
and the config helpers (config.py)."""
