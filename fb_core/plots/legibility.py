"""Checks that a drawn figure can be read, from matplotlib's own extents (display pixels after a
draw), so that a test can fail a figure the way a reader would:

- ``legend_overlaps``: a legend box that covers plotted data: line vertices and points sampled
  along each line's segments, scatter and error-bar points, and bars (rectangles);
- ``low_contrast_texts``: a text drawn inside the axes whose colour has a WCAG 2 contrast ratio
  below 4.5 (level AA for normal text) with what lies under it: an image's pixel (a heatmap's
  cell), a bar, or the axes' face;
- ``contrast_ratio`` and ``readable_on``: the WCAG 2 formula and the text colour (black or white)
  with the higher contrast on a background, for labels drawn on coloured cells.

``figure_problems`` gives both lists for a figure; the book's ``show_figure`` records them with
the figure, and the tests fail a page that has any.
"""

from __future__ import annotations

import numpy as np

AA_RATIO = 4.5  # WCAG 2.x level AA, normal text


def _relative_luminance(rgb) -> float:
    c = np.asarray(rgb, dtype=float)[:3]
    c = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2])


def contrast_ratio(fg, bg) -> float:
    """WCAG 2 contrast ratio of two colours (anything matplotlib.colors.to_rgb accepts), 1 to 21."""
    from matplotlib.colors import to_rgb

    a, b = _relative_luminance(to_rgb(fg)), _relative_luminance(to_rgb(bg))
    hi, lo = max(a, b), min(a, b)
    return (hi + 0.05) / (lo + 0.05)


def readable_on(bg) -> str:
    """'black' or 'white', whichever has the higher contrast with background `bg`."""
    return "black" if contrast_ratio("black", bg) >= contrast_ratio("white", bg) else "white"


def _line_points(line, per_segment: int = 24) -> np.ndarray:
    xy = np.asarray(
        line.get_transform().transform(np.column_stack([line.get_xdata(orig=False), line.get_ydata(orig=False)])),
        dtype=float,
    )
    xy = xy[np.isfinite(xy).all(1)]
    if len(xy) < 2 or line.get_linestyle() in ("None", "none", "", " "):
        return xy
    t = np.linspace(0.0, 1.0, per_segment, endpoint=False)[:, None, None]
    seg = xy[:-1][None] + t * (xy[1:] - xy[:-1])[None]  # points along each segment
    return np.concatenate([seg.reshape(-1, 2), xy[-1:]])


def _data_points(ax) -> np.ndarray:
    """Display coordinates of the data drawn in `ax`: lines (vertices and along segments),
    collections (scatter offsets, error-bar segment ends)."""
    from matplotlib.collections import LineCollection

    pts = [_line_points(ln) for ln in ax.lines if ln.get_visible()]
    for c in ax.collections:
        if not c.get_visible():
            continue
        if isinstance(c, LineCollection):
            for seg in c.get_segments():
                seg = np.asarray(seg, dtype=float)
                if len(seg):
                    pts.append(c.get_transform().transform(seg))
            continue
        offs = np.asarray(c.get_offsets(), dtype=float)
        if offs.size:
            tr = c.get_offset_transform()
            pts.append(tr.transform(offs))
    pts = [p for p in pts if len(p)]
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _bars(ax) -> list:
    from matplotlib.patches import Rectangle

    return [
        p
        for p in ax.patches
        if isinstance(p, Rectangle) and p.get_visible() and p.get_width() != 0 and p.get_height() != 0
    ]


def _title(ax) -> str:
    return ax.get_title() or ax.get_ylabel() or "axes"


def legend_overlaps(fig, pad: float = 1.0, draw: bool = True) -> list[dict]:
    """One entry per legend that covers plotted data of its own axes (or, for a figure legend,
    of any axes): the axes' title, how many data points lie inside the legend's box and how many
    bars it overlaps. An empty list: every legend sits clear of the data."""
    from matplotlib.transforms import Bbox

    if draw:
        fig.canvas.draw()
    out = []
    legends = [(ax, ax.get_legend(), [ax]) for ax in fig.axes if ax.get_legend() is not None]
    legends += [(None, lg, list(fig.axes)) for lg in fig.legends]
    for owner, lg, axes in legends:
        if not lg.get_visible():
            continue
        box = lg.get_window_extent()
        box = Bbox.from_extents(box.x0 + pad, box.y0 + pad, box.x1 - pad, box.y1 - pad)
        inside = bars = 0
        for ax in axes:
            pts = _data_points(ax)
            clip = ax.get_window_extent()
            if len(pts):
                pts = pts[
                    (pts[:, 0] >= clip.x0) & (pts[:, 0] <= clip.x1) & (pts[:, 1] >= clip.y0) & (pts[:, 1] <= clip.y1)
                ]
                inside += int(
                    ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)).sum()
                )
            bars += sum(1 for p in _bars(ax) if p.get_window_extent().overlaps(box))
        if inside or bars:
            out.append(
                {"axes": _title(owner) if owner is not None else "figure legend", "points": inside, "bars": bars}
            )
    return out


def _background(ax, x: float, y: float):
    """The colour under display point (x, y) of `ax`: the topmost image pixel there, else a bar
    containing it, else the axes' face colour."""
    for im in reversed(ax.images):
        if not im.get_visible() or not im.get_window_extent().contains(x, y):
            continue
        arr = im.get_array()
        if arr is None:
            continue
        x0, x1, y0, y1 = im.get_extent()
        dx, dy = ax.transData.inverted().transform((x, y))
        h, w = arr.shape[:2]
        col = int(np.clip(np.floor((dx - x0) / (x1 - x0) * w), 0, w - 1))
        row = int(np.clip(np.floor((dy - y0) / (y1 - y0) * h), 0, h - 1))
        if im.origin == "upper":
            row = h - 1 - row if y1 > y0 else row
        v = arr[row, col]
        if np.ma.is_masked(v):
            continue
        rgba = (
            im.to_rgba(v) if arr.ndim == 2 else (np.asarray(v, dtype=float) / (255.0 if arr.dtype == np.uint8 else 1.0))
        )
        return tuple(np.asarray(rgba, dtype=float)[:3])
    for p in reversed(_bars(ax)):
        if p.get_window_extent().contains(x, y) and p.get_fill():
            return p.get_facecolor()[:3]
    return ax.get_facecolor()[:3]


def low_contrast_texts(fig, ratio: float = AA_RATIO, draw: bool = True) -> list[dict]:
    """Texts drawn in the axes (ax.text, annotations) whose contrast with what lies under their
    centre is below `ratio`: one entry each with the text, its contrast and the two colours."""
    from matplotlib.colors import to_hex

    if draw:
        fig.canvas.draw()
    out = []
    for ax in fig.axes:
        for t in ax.texts:
            if not t.get_visible() or not t.get_text().strip():
                continue
            ext = t.get_window_extent()
            x, y = (ext.x0 + ext.x1) / 2, (ext.y0 + ext.y1) / 2
            bg = _background(ax, x, y)
            r = contrast_ratio(t.get_color(), bg)
            if r < ratio:
                out.append(
                    {
                        "axes": _title(ax),
                        "text": t.get_text().strip(),
                        "contrast": round(r, 2),
                        "color": to_hex(t.get_color()),
                        "background": to_hex(bg),
                    }
                )
    return out


PHONE_COLUMN_PX = 358  # the book's text column on a 390 px phone screen (measured in headless Chromium)
PHONE_MIN_LABEL_PX = 9.0  # the smallest label a phone reader is asked to read (issue 39)
#: On a phone (the book's CSS, _static/fb.css, below 600 px) a figure of a page is shown at its own size in a box that
#: scrolls sideways, at most 230 % of the screen's width: 897 px on a 390 px phone (the page itself never scrolls
#: sideways; the browser test checks both). A folded figure (the claims page's forest plots) fits the column instead.
PHONE_SCREEN_PX = 390
PHONE_FIGURE_MAX_PX = 2.3 * PHONE_SCREEN_PX


def smallest_label(fig, column_px: float = PHONE_COLUMN_PX, draw: bool = True) -> dict:
    """The smallest visible text of a figure and the px it is shown at in a box of `column_px`:
    a figure is shown at its own size (its tight bounding box at figure.dpi), scaled down to fit
    the box (the column, PHONE_COLUMN_PX, for a folded figure; PHONE_FIGURE_MAX_PX, the phone's
    sideways-scrolling figure box, for a page's figure). {'smallest_font_pt', 'natural_width_px',
    'label_px_phone', 'smallest_text'}."""
    from matplotlib.text import Text

    if draw:
        fig.canvas.draw()
    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip() and t.figure is fig]
    if not texts:
        return {"smallest_font_pt": None, "natural_width_px": None, "label_px_phone": None, "smallest_text": None}
    small = min(texts, key=lambda t: t.get_fontsize())
    renderer = fig.canvas.get_renderer()
    width_in = fig.get_tightbbox(renderer).width  # inches
    dpi = fig.dpi
    natural = width_in * dpi
    pt = float(small.get_fontsize())
    return {
        "smallest_font_pt": pt,
        "natural_width_px": round(float(natural), 1),
        "label_px_phone": round(float(pt * dpi / 72.0 * min(1.0, column_px / natural)), 2),
        "smallest_text": small.get_text()[:40],
    }


def text_overlaps(fig, draw: bool = True, tolerance: float = 1.0) -> list[dict]:
    """Pairs of visible texts of a figure whose drawn extents overlap by more than `tolerance` px
    each way (a tick label running into a value, a label into a title): [{'a', 'b'}] of their
    texts. Texts are tick labels, axis labels, titles, legend entries, annotations and free texts."""
    from matplotlib.text import Text

    if draw:
        fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    tick_labels, drawn = set(), set()  # a tick outside the view keeps a visible label that is never drawn
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                tick_labels.update((id(tick.label1), id(tick.label2)))
            for tick in axis._update_ticks():  # matplotlib's own list of the ticks it draws
                drawn.update((id(tick.label1), id(tick.label2)))
    texts = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip() or t.figure is not fig:
            continue
        if id(t) in tick_labels and id(t) not in drawn:
            continue
        try:
            bb = t.get_window_extent(renderer)
        except (RuntimeError, ValueError):
            continue
        if bb.width > 0 and bb.height > 0 and all(np.isfinite([bb.x0, bb.y0, bb.x1, bb.y1])):
            texts.append((t, bb))
    out = []
    for i, (t, a) in enumerate(texts):
        for u, b in texts[i + 1 :]:
            w = min(a.x1, b.x1) - max(a.x0, b.x0)
            h = min(a.y1, b.y1) - max(a.y0, b.y0)
            if w > tolerance and h > tolerance:
                out.append({"a": t.get_text()[:40], "b": u.get_text()[:40]})
    return out


def figure_problems(fig, phone_px: float = PHONE_COLUMN_PX) -> dict:
    """{'legend_overlaps': [...], 'low_contrast': [...], 'phone': smallest_label(fig, phone_px), 'text_overlaps':
    [...]}: the lists empty for a legible figure (one draw gives every extent). `phone_px`: the widest the figure
    is shown on a 390 px phone (PHONE_COLUMN_PX: it fits the column; PHONE_FIGURE_MAX_PX: a page's figure box)."""
    fig.canvas.draw()
    return {
        "legend_overlaps": legend_overlaps(fig, draw=False),
        "low_contrast": low_contrast_texts(fig, draw=False),
        "phone": {**smallest_label(fig, phone_px, draw=False), "shown_max_px": round(float(phone_px), 1)},
        "text_overlaps": text_overlaps(fig, draw=False),
    }
