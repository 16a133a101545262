"""One function per paper figure, each returning a matplotlib Figure (no files written, no
state kept): notebooks, the CLI and tests call the same function. Shared style in
``fb_core.plots.style``."""
