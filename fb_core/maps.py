"""The maze layouts, defined once and shared by the discrete gridworlds and the continuous
point mazes.

A map is a tuple of text rows; '#' is a wall cell, '.' a free cell. Row i, column j is maze
cell (i, j). In the continuous mazes (OGBench's convention) cell (i, j) is centred at
x = 4 j - 4, y = 4 i - 4, so row index grows with y: plots use ``origin="lower"``.

- ``four-rooms``: ours (OGBench has no four-rooms map). A 9 x 9 map: a 7 x 7 interior split by
  a plus-shaped wall into four rooms of 3 x 3 cells, with one door in the middle of each arm
  of the plus. The paper calls it the easiest of the three tasks; a probe trained FB on this
  layout in minutes on a 2-core CPU (``docs/fb-algorithm.md``, "The probe behind the reduced
  sizes").
- ``maze``: OGBench's ``medium`` map (8 x 8), copied from ogbench 1.2.2
  ``ogbench/locomaze/maze.py``.
- ``large-maze``: OGBench's ``large`` map (9 x 12), from the same file.

A test checks the two OGBench maps against the installed ogbench package.
"""

from __future__ import annotations

import numpy as np

from fb_core.errors import UsageError

MAPS: dict[str, tuple[str, ...]] = {
    "four-rooms": (
        "#########",
        "#...#...#",
        "#.......#",
        "#...#...#",
        "##.###.##",
        "#...#...#",
        "#.......#",
        "#...#...#",
        "#########",
    ),
    "maze": (
        "########",
        "#..##..#",
        "#..#...#",
        "##...###",
        "#..#...#",
        "#.#..#.#",
        "#...#..#",
        "########",
    ),
    "large-maze": (
        "############",
        "#....#.....#",
        "#.##.#.#.#.#",
        "#......#...#",
        "#.####.###.#",
        "#..#.#.....#",
        "##.#.#.#.###",
        "#..#...#...#",
        "############",
    ),
}

#: The OGBench ``maze_type`` behind each map (None: defined here, not in OGBench).
OGBENCH_MAZE_TYPE: dict[str, str | None] = {"four-rooms": None, "maze": "medium", "large-maze": "large"}

MAP_NAMES: tuple[str, ...] = tuple(MAPS)


def maze_map(name: str) -> np.ndarray:
    """The map as an int array of shape (rows, cols): 1 for a wall cell, 0 for a free cell."""
    if name not in MAPS:
        raise UsageError(f"invalid env {name!r}: choose from {', '.join(map(repr, MAP_NAMES))}")
    return np.array([[1 if ch == "#" else 0 for ch in row] for row in MAPS[name]], dtype=np.int64)


def free_cells(name: str) -> np.ndarray:
    """The free maze cells (i, j), shape (n_free, 2), in row-major order."""
    return np.argwhere(maze_map(name) == 0)
