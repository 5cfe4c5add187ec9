"""One look for every figure, rendered the same way everywhere (Agg, fixed fonts and sizes),
the keys and bars the figures share, and :func:`layout_problems`, the readability check that
the figure tests run on every figure."""

from __future__ import annotations

import functools
import itertools
import os
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
from matplotlib import colormaps  # noqa: E402
from matplotlib.cm import ScalarMappable  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap, to_hex, to_rgba_array  # noqa: E402
from matplotlib.container import BarContainer, ErrorbarContainer  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from matplotlib.ticker import FixedLocator  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

MIN_DPI = 150
MIN_WIDTH_IN = 4.0  # the narrowest figure, 600 px at MIN_DPI: a lone panel is not a thumbnail
MIN_FONT_PT = 6.0   # 12 px at MIN_DPI, the smallest text that still reads at 100 % zoom
RC = {
    "font.family": "DejaVu Sans",  # ships with matplotlib, so glyphs match everywhere
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "figure.titlesize": 9,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": MIN_DPI,
    "savefig.dpi": MIN_DPI,
    "lines.linewidth": 1.0,
    "svg.hashsalt": "motorloop",
    "path.simplify": False,
}
PNG_METADATA = {"Software": None}  # no version string: identical pixels give identical files
REFERENCE_COLOUR = "0.6"  # grey: references (minimum-jerk paths, recordings, chance lines)


def styled(draw):
    """Decorate a drawing function so that everything it creates takes :data:`RC`.

    Text sizes and tick styles are fixed when an artist is created, so the style must be
    active while the figure is drawn, not only when it is saved.
    """
    @functools.wraps(draw)
    def wrapper(*args, **kwargs):
        with plt.rc_context(RC):
            return draw(*args, **kwargs)
    return wrapper


def new_figure(n_rows: int, n_cols: int, panel_size=(2.4, 2.2)):
    """A figure with a grid of axes in the project style; returns (figure, 2-D array of axes).

    The figure is at least :data:`MIN_WIDTH_IN` wide.
    """
    width = max(panel_size[0] * n_cols, MIN_WIDTH_IN)
    with plt.rc_context(RC):
        fig, axes = plt.subplots(n_rows, n_cols, squeeze=False,
                                 figsize=(width, panel_size[1] * n_rows), layout="constrained")
    return fig, axes


def banded_figure(bands, panel_size=(2.4, 2.2)):
    """A figure of horizontal bands, each its own grid of axes, laid out apart so that one
    band's legends and colour bars do not widen the columns of the others.

    Parameters
    ----------
    bands : sequence of (n_rows, n_cols)
    panel_size : (width, height) in inches

    Returns
    -------
    (figure, list of 2-D arrays of axes, one per band)
    """
    width = max(max(n_cols for _, n_cols in bands) * panel_size[0], MIN_WIDTH_IN)
    heights = [n_rows for n_rows, _ in bands]
    with plt.rc_context(RC):
        fig = plt.figure(figsize=(width, panel_size[1] * sum(heights)), layout="constrained")
        bands_figures = fig.subfigures(len(bands), 1, height_ratios=heights, squeeze=False)
        axes = [band.subplots(n_rows, n_cols, squeeze=False)
                for band, (n_rows, n_cols) in zip(bands_figures[:, 0], bands)]
    return fig, axes


def index_colours(n: int, cmap: str = "viridis", cyclic: bool = False) -> list:
    """``n`` colours spread over ``cmap``, one per condition, speed or example.

    ``cyclic`` (for hue maps such as hsv, whose ends are one colour) keeps the last colour off
    the first.
    """
    span = n if cyclic else max(n - 1, 1)
    return [colormaps[cmap](k / span) for k in range(n)]


def colour_key(axes, colours, labels, title: str, location: str = "right",
               max_ticks: int = 9):
    """A colour bar beside ``axes`` (an Axes or a list of them) with one block per colour, so
    that colours standing for conditions, speeds or examples have a key.

    ``location`` is where the bar goes ("right" or "bottom"); at most ``max_ticks`` blocks are
    labelled, evenly spread, when there are more.
    """
    n = len(colours)
    mappable = ScalarMappable(norm=BoundaryNorm(np.arange(n + 1) - 0.5, n),
                              cmap=ListedColormap(list(colours)))
    ticks = np.arange(0, n, int(np.ceil(n / max_ticks)))
    first = np.ravel(axes)[0]
    bar = first.figure.colorbar(mappable, ax=axes, location=location, aspect=25, pad=0.02)
    bar.set_ticks(ticks, labels=[str(labels[i]) for i in ticks])
    if location == "bottom" and max(len(str(label)) for label in labels) > 3:
        # side by side, words would run into each other
        plt.setp(bar.ax.get_xticklabels(), rotation=35, ha="right", rotation_mode="anchor")
    bar.set_label(title)
    bar.ax.tick_params(length=0)
    return bar


def legend_outside(ax, handles=None, **kwargs):
    """A legend to the right of ``ax``, clear of the data (the constrained layout makes room);
    of ``handles`` where given, else of the labelled artists of ``ax``."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    else:
        labels = [handle.get_label() for handle in handles]
    return ax.legend(handles, labels, **{"loc": "upper left", "bbox_to_anchor": (1.02, 1.0),
                                         "borderaxespad": 0.0, **kwargs})


def key_line(label: str, **style) -> Line2D:
    """A legend entry for a line style that no plotted artist carries a label for."""
    return Line2D([], [], label=label, **style)


def grouped_bars(ax, values, groups, members, ylabel, errors=None, legend: bool = True):
    """Bars of ``values`` (group, member) side by side per group, one colour per member.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    values : ndarray (group, member) or (group,)
    groups, members : sequence
        Tick labels, and the members' names in the legend.
    ylabel : str
    errors : ndarray (2, group, member), optional
        Lower and upper ends of each bar's confidence interval, drawn as error bars.
    legend : bool, default True
        Key the members in a legend beside the axes (off where a neighbour keys them).
    """
    values = np.asarray(values, float).reshape(len(groups), -1)
    width = 0.8 / len(members)
    for i, member in enumerate(members):
        yerr = None
        if errors is not None:
            ends = np.asarray(errors, float).reshape(2, len(groups), -1)[:, :, i]
            yerr = np.abs(ends - values[:, i])
        ax.bar(np.arange(len(groups)) + i * width, values[:, i], width, yerr=yerr,
               capsize=1.5, error_kw={"lw": 0.6}, label=str(member))
    category_ticks(ax, np.arange(len(groups)) + 0.4 - width / 2, groups)
    ax.set_ylabel(ylabel)
    if legend:
        legend_outside(ax)


def score_limits(ax, values, top: float = 1.0) -> None:
    """y limits for scores bounded above by ``top`` (correlations, R²): up to ``top`` and down
    past the lowest value (or 0), so that every bar is inside the axes."""
    finite = np.asarray(values, float)[np.isfinite(values)]
    bottom = min(0.0, float(finite.min())) if finite.size else 0.0
    ax.set_ylim(bottom - 0.05 * (top - bottom), top)


def category_ticks(ax, positions, labels) -> None:
    """Category names as x tick labels, slanted and right-aligned at their tick so that long
    names do not run into each other."""
    ax.set_xticks(positions, [str(label) for label in labels], rotation=35, ha="right",
                  rotation_mode="anchor")


def save_figure(fig, path: str | os.PathLike) -> Path:
    """Write ``fig`` as PNG atomically and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    with plt.rc_context(RC):
        fig.savefig(tmp, format="png", metadata=PNG_METADATA)
    plt.close(fig)
    tmp.replace(path)
    return path


# ---------------------------------------------------------------------- readability check

_TOLERANCE_PX = 1.0  # touching is fine: antialiasing spreads glyphs by about a pixel
_COLOUR_TOLERANCE = 0.02  # largest RGB channel difference between two views of one colour
_NO_LINE = ("None", "", " ")


def layout_problems(fig) -> list[str]:
    """Draw ``fig`` in the project style and list what would stop a reader using it.

    Checks: resolution and size (:data:`MIN_DPI`, :data:`MIN_WIDTH_IN`); text smaller than
    :data:`MIN_FONT_PT`; text (titles, axis and tick labels, annotations, legends) outside the
    canvas; texts overlapping each other (tick labels of one axis above all; a legend's own
    texts are laid out by the legend and not compared); legends over plotted data (line
    points and segments, bars and other patches, scatter points) of any axes; bars and
    scatter points outside the axis limits; data axes without an x, y (or z) label, where an
    axis whose tick labels are category names names itself; colour bars without a label; and,
    in axes that show more than one colour or line style, colours that no legend entry or
    colour bar keys and line styles that no legend entry keys.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    list of str
        One line per problem, naming the panel (by its title, else its place in the figure)
        and the artist; empty for a readable figure.
    """
    with plt.rc_context(RC):
        fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    problems = []
    if fig.dpi < MIN_DPI:
        problems.append(f"figure: {fig.dpi:g} dpi, below {MIN_DPI}")
    if fig.get_figwidth() < MIN_WIDTH_IN - 1e-9:
        problems.append(f"figure: {fig.get_figwidth():.2f} in wide, below {MIN_WIDTH_IN:g}")
    texts = _drawn_texts(fig)
    for name, text, _ in texts:
        if text.get_fontsize() < MIN_FONT_PT - 1e-9:
            problems.append(f"{name}: {text.get_fontsize():g} pt, below {MIN_FONT_PT:g}")
        if not _inside(text.get_window_extent(renderer), fig.bbox):
            problems.append(f"{name}: outside the canvas")
    problems += _text_overlaps(texts, renderer)
    data_axes = _data_axes(fig)
    for ax in data_axes:
        problems += _off_axis_data(ax) + _missing_labels(ax) + _missing_keys(ax, fig)
    for legend in _legends(fig):
        box = legend.get_window_extent(renderer)
        for ax in data_axes:
            hits = [a for a in _data_artists(ax) if _covers(box, a)]
            if hits:
                problems.append(f"legend of {_panel(legend.axes or fig)} covers "
                                f"{_artist_kind(hits[0])} of {_panel(ax)}")
    for ax in fig.axes:
        bar = getattr(ax, "_colorbar", None)  # how matplotlib marks a colour bar's axes
        if bar is not None and not bar.long_axis.get_label().get_text():
            problems.append(f"{_panel(ax)}: colour bar without a label")
    return problems


def _inside(box, canvas) -> bool:
    return (box.x0 >= canvas.x0 - _TOLERANCE_PX and box.y0 >= canvas.y0 - _TOLERANCE_PX
            and box.x1 <= canvas.x1 + _TOLERANCE_PX and box.y1 <= canvas.y1 + _TOLERANCE_PX)


def _panel(owner) -> str:
    """A panel's name in a report: its title, else its place in the figure."""
    if not hasattr(owner, "get_title"):
        return "the figure"
    title = " ".join(owner.get_title(loc) for loc in ("left", "center", "right")).strip()
    place = f"panel {owner.get_figure(root=True).axes.index(owner) + 1}"
    return f"{place} {' '.join(title.split())!r}" if title else place


def _axes_axis(ax):
    """The x, y (and z, for 3-D axes) Axis objects of ``ax`` with their letters."""
    return [(letter, getattr(ax, f"{letter}axis")) for letter in "xyz"
            if hasattr(ax, f"{letter}axis")]


def _axis_drawn(ax) -> bool:
    """Whether ``ax`` draws its axes (3-D axes draw their own and keep the 2-D ones off)."""
    return ax._axis3don if hasattr(ax, "zaxis") else ax.axison


def _drawn_ticklabels(axis) -> list:
    """The tick labels of ``axis`` that are drawn: visible, not empty, inside the view."""
    lo, hi = sorted(axis.get_view_interval())
    slack = (hi - lo) * 1e-9
    labels = []
    for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
        if tick.get_visible() and lo - slack <= tick.get_loc() <= hi + slack:
            labels += [label for label in (tick.label1, tick.label2)
                       if label.get_visible() and label.get_text()]
    return labels


def _drawn_texts(fig) -> list[tuple]:
    """(name, Text, legend or None) for every text the figure draws."""
    shown = lambda text: text is not None and text.get_visible() and text.get_text()
    # a figure's texts hold its suptitle and super-labels too
    out = [(f"figure text {t.get_text()!r}", t, None)
           for figure in _figures(fig) for t in figure.texts if shown(t)]
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        panel = _panel(ax)
        out += [(f"{panel}: title", t, None)
                for t in (ax.title, ax._left_title, ax._right_title) if shown(t)]
        out += [(f"{panel}: text {t.get_text()!r}", t, None) for t in ax.texts if shown(t)]
        if _axis_drawn(ax):
            for letter, axis in _axes_axis(ax):
                out += [(f"{panel}: {letter} {kind}", t, None) for kind, t in
                        (("label", axis.label), ("offset", axis.offsetText)) if shown(t)]
                out += [(f"{panel}: {letter} tick label {t.get_text()!r}", t, None)
                        for t in _drawn_ticklabels(axis)]
    for legend in _legends(fig):
        owner = _panel(legend.axes or fig)
        out += [(f"legend of {owner}: {t.get_text()!r}", t, legend)
                for t in (legend.get_title(), *legend.get_texts()) if shown(t)]
    return out


def _figures(fig) -> list:
    """``fig`` and its subfigures, nested ones too (each holds its own texts and legends)."""
    return [fig, *(sub for child in fig.subfigs for sub in _figures(child))]


def _legends(fig) -> list:
    found = [*(lg for figure in _figures(fig) for lg in figure.legends),
             *(ax.get_legend() for ax in fig.axes)]
    return [legend for legend in found if legend is not None and legend.get_visible()]


def _text_box(text, renderer) -> np.ndarray:
    """The corners (4, 2) of ``text``'s rotated box in pixels. The drawn extent is the
    axis-aligned box around it, which overlaps a neighbour's for slanted labels that do not;
    the rotated box has the same centre and the size of the unrotated text."""
    box = text.get_window_extent(renderer)
    angle = text.get_rotation()
    if angle % 90 == 0:
        return np.array([[box.x0, box.y0], [box.x1, box.y0], [box.x1, box.y1],
                         [box.x0, box.y1]])
    text.set_rotation(0)
    flat = text.get_window_extent(renderer)
    text.set_rotation(angle)
    half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [flat.width / 2, flat.height / 2]
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    return half @ np.array([[c, s], [-s, c]]) + [(box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2]


def _boxes_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex quadrilaterals overlap by more than the tolerance (separating axes:
    they are apart if their projections on some edge normal are apart)."""
    for quad in (a, b):
        edges = np.roll(quad, -1, axis=0) - quad
        for normal in np.stack([-edges[:, 1], edges[:, 0]], axis=1):
            length = np.hypot(*normal)
            if length == 0:
                continue
            pa, pb = a @ normal / length, b @ normal / length
            if pa.max() <= pb.min() + _TOLERANCE_PX or pb.max() <= pa.min() + _TOLERANCE_PX:
                return False
    return True


def _text_overlaps(texts, renderer) -> list[str]:
    boxes = [_text_box(text, renderer) for _, text, _ in texts]
    return [f"{name_a} overlaps {name_b}"
            for (i, (name_a, _, legend_a)), (j, (name_b, _, legend_b))
            in itertools.combinations(enumerate(texts), 2)
            if (legend_a is None or legend_a is not legend_b)
            and _boxes_overlap(boxes[i], boxes[j])]


def _data_axes(fig) -> list:
    """Visible axes with their axis drawn and something plotted, colour bars left out."""
    return [ax for ax in fig.axes
            if ax.get_visible() and _axis_drawn(ax) and getattr(ax, "_colorbar", None) is None
            and (ax.lines or ax.patches or ax.collections or ax.images)]


def _errorbar_parts(ax) -> set[int]:
    """ids of the error bars' lines and caps: they belong to a keyed bar or line."""
    parts = set()
    for container in ax.containers:
        bars = container if isinstance(container, ErrorbarContainer) else getattr(
            container, "errorbar", None)
        if bars is not None:
            _, caps, lines = bars.lines
            parts |= {id(artist) for artist in (*caps, *lines)}
    return parts


def _plotted(ax) -> list:
    """Every visible line, patch and collection of ``ax`` but error bars."""
    skip = _errorbar_parts(ax)
    return [artist for artist in (*ax.lines, *ax.patches, *ax.collections)
            if artist.get_visible() and id(artist) not in skip]


def _data_artists(ax) -> list:
    """What ``ax`` plots in data coordinates. Spans and reference lines placed in axes
    coordinates (``axhline``, ``axvspan``) run across the whole axes, so no legend inside it
    could avoid them; they are left out."""
    return [artist for artist in _plotted(ax)
            if (artist.get_offset_transform() if isinstance(artist, PathCollection)
                else artist.get_transform()).contains_branch(ax.transData)]


def _artist_kind(artist) -> str:
    label = artist.get_label()
    kind = type(artist).__name__
    return f"{kind} {label!r}" if label and not label.startswith("_") else kind


def _segments_hit(points: np.ndarray, box) -> bool:
    """Whether the polyline through ``points`` (n, 2; NaN breaks it) enters ``box`` by more
    than the tolerance (Liang-Barsky clipping of every segment)."""
    points = np.vstack([points, points[-1:]]) if len(points) == 1 else points
    p0, d = points[:-1], np.diff(points, axis=0)
    finite = np.isfinite(p0).all(1) & np.isfinite(d).all(1)
    p0, d = p0[finite], d[finite]
    lo = np.array([box.x0, box.y0]) + _TOLERANCE_PX
    hi = np.array([box.x1, box.y1]) - _TOLERANCE_PX
    t_in, t_out = np.zeros(len(p0)), np.ones(len(p0))
    for k in range(2):
        moving = d[:, k] != 0
        t_out[~moving & ((p0[:, k] < lo[k]) | (p0[:, k] > hi[k]))] = -1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo[k] - p0[:, k]) / d[:, k], (hi[k] - p0[:, k]) / d[:, k]
        t_in = np.where(moving, np.maximum(t_in, np.minimum(t1, t2)), t_in)
        t_out = np.where(moving, np.minimum(t_out, np.maximum(t1, t2)), t_out)
    return bool(np.any(t_in <= t_out))


def _points_in(points: np.ndarray, box, radius: float) -> bool:
    lo = np.array([box.x0, box.y0]) - radius + _TOLERANCE_PX
    hi = np.array([box.x1, box.y1]) + radius - _TOLERANCE_PX
    return bool(np.any(np.all((points >= lo) & (points <= hi), axis=1)))


def _covers(box, artist) -> bool:
    """Whether the legend box ``box`` (pixels) covers part of ``artist`` as drawn, that is
    inside its clip box (a bar from 0 on a log axis runs to minus infinity, unseen)."""
    clip = artist.get_clip_box() if artist.get_clip_on() else None
    if clip is not None:
        box = Bbox.intersection(box, clip)
        if box is None:
            return False
    px_per_pt = artist.figure.dpi / 72.0  # marker sizes are in points
    if isinstance(artist, Line2D):
        points = artist.get_transform().transform(artist.get_path().vertices)
        if artist.get_linestyle() not in _NO_LINE and _segments_hit(points, box):
            return True
        return (artist.get_marker() not in (*_NO_LINE, None)
                and _points_in(points, box, artist.get_markersize() * px_per_pt / 2))
    if isinstance(artist, PathCollection):
        sizes = artist.get_sizes()
        radius = np.sqrt(sizes.max() if sizes.size else 0.0) * px_per_pt / 2
        return _points_in(artist.get_offset_transform().transform(artist.get_offsets()), box,
                          radius)
    if isinstance(artist, Patch):
        paths, filled = [artist.get_path()], artist.get_fill()
    else:
        paths = artist.get_paths()
        filled = bool(np.any(to_rgba_array(artist.get_facecolor())[:, 3] > 0))
    centre = [(box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2]
    for path in paths:
        shown = artist.get_transform().transform_path(path)
        for polygon in shown.to_polygons(closed_only=False):
            if len(polygon) and _segments_hit(np.vstack([polygon, polygon[:1]]), box):
                return True
            # a legend wholly inside a filled shape (a wide bar, a band) crosses no edge
            if filled and len(polygon) > 2 and MplPath(polygon).contains_point(centre):
                return True
    return False


def _off_axis_data(ax) -> list[str]:
    """Bars whose value end, and scatter points, that fall outside the axis limits (3-D axes
    clip nothing and are left out)."""
    if hasattr(ax, "get_zlim"):
        return []
    limits = {"x": sorted(ax.get_xlim()), "y": sorted(ax.get_ylim())}
    problems = []
    for container in ax.containers:
        if not isinstance(container, BarContainer):
            continue
        letter = "y" if container.orientation == "vertical" else "x"
        lo, hi = limits[letter]
        for bar in container.patches:
            end = (bar.get_y() + bar.get_height() if letter == "y"
                   else bar.get_x() + bar.get_width())
            if np.isfinite(end) and not lo - 1e-9 * (hi - lo) <= end <= hi + 1e-9 * (hi - lo):
                problems.append(f"{_panel(ax)}: bar {container.get_label()!r} ends at "
                                f"{end:.3g}, outside the {letter} limits {lo:.3g}..{hi:.3g}")
    for artist in ax.collections:
        if isinstance(artist, PathCollection) and artist.get_offset_transform() is ax.transData:
            xy = np.asarray(artist.get_offsets(), float).reshape(-1, 2)
            outside = np.isfinite(xy).all(1) & (
                (xy[:, 0] < limits["x"][0]) | (xy[:, 0] > limits["x"][1])
                | (xy[:, 1] < limits["y"][0]) | (xy[:, 1] > limits["y"][1]))
            if outside.any():
                problems.append(f"{_panel(ax)}: {int(outside.sum())} points of "
                                f"{_artist_kind(artist)} outside the axis limits")
    return problems


def _is_number(text: str) -> bool:
    try:
        float(text.replace("\N{MINUS SIGN}", "-"))
    except ValueError:
        return False
    return True


def _is_categorical(axis) -> bool:
    """Whether the axis's tick labels are category names, which label the axis themselves."""
    labels = [t.get_text() for t in _drawn_ticklabels(axis)]
    return (isinstance(axis.get_major_locator(), FixedLocator) and bool(labels)
            and not any(_is_number(label) for label in labels))


def _missing_labels(ax) -> list[str]:
    return [f"{_panel(ax)}: no {letter} label" for letter, axis in _axes_axis(ax)
            if not axis.label.get_text() and not _is_categorical(axis)]


def _colours(artist) -> np.ndarray:
    """The RGB colours (n, 3) an artist shows: its line, its fill, else its edge (transparent
    ones left out)."""
    if isinstance(artist, Line2D):
        rgba = to_rgba_array(artist.get_color())
    elif isinstance(artist, Patch):
        rgba = to_rgba_array(artist.get_facecolor() if artist.get_fill()
                             else artist.get_edgecolor())
    else:
        rgba = to_rgba_array(artist.get_facecolor())
        if not np.any(rgba[:, 3] > 0):
            rgba = to_rgba_array(artist.get_edgecolor())
    return rgba[rgba[:, 3] > 0, :3]


def _linestyle(line: Line2D) -> str | None:
    style = line.get_linestyle()
    return None if style in _NO_LINE else style


def _keys(fig):
    """The colours (n, 3) and line styles that the figure's legends key, and the colour maps
    of its colour bars."""
    colours, styles, cmaps = [np.zeros((0, 3))], set(), []
    for legend in _legends(fig):
        for handle in legend.legend_handles:
            if isinstance(handle, Line2D):
                colours.append(to_rgba_array([handle.get_color(),
                                              handle.get_markerfacecolor()])[:, :3])
                styles.add(_linestyle(handle))
            elif handle is not None:
                colours.append(_colours(handle))
    for ax in fig.axes:
        bar = getattr(ax, "_colorbar", None)
        if bar is not None:
            cmaps.append(bar.cmap)
            n = bar.cmap.N if isinstance(bar.cmap, ListedColormap) else 256
            colours.append(bar.cmap(np.linspace(0, 1, n))[:, :3])
    return np.vstack(colours), styles - {None}, cmaps


def _matches(colours: np.ndarray, keyed: np.ndarray) -> np.ndarray:
    """Per colour, whether some keyed colour is the same within the tolerance."""
    if not len(keyed):
        return np.zeros(len(colours), bool)
    return (np.abs(colours[:, None] - keyed[None]).max(-1) < _COLOUR_TOLERANCE).any(1)


def _missing_keys(ax, fig) -> list[str]:
    """Colours and line styles of ``ax`` without a key, where it shows more than one (a lone
    colour and style are what the axis labels name)."""
    artists = _plotted(ax)
    shown = np.vstack([np.zeros((0, 3)), *(_colours(a) for a in artists)])
    distinct = np.unique(np.round(shown / _COLOUR_TOLERANCE), axis=0)
    lines = [a for a in artists if isinstance(a, Line2D) and _linestyle(a)]
    styles = {_linestyle(a) for a in lines}
    if len(distinct) <= 1 and len(styles) <= 1:
        return []
    keyed, keyed_styles, cmaps = _keys(fig)
    loose = []
    for artist in artists:
        if getattr(artist, "get_array", lambda: None)() is not None and artist.get_cmap() in cmaps:
            continue  # coloured by a colour map that a colour bar keys
        colours = _colours(artist)[~_matches(_colours(artist), keyed)]
        loose += [f"{_artist_kind(artist)} in {to_hex(colours[0])}"] if len(colours) else []
    problems = [f"{_panel(ax)}: no key for the colour of {len(loose)} artists ({loose[0]}, ...)"
                ] if loose else []
    if len(styles) > 1:
        problems += [f"{_panel(ax)}: line style {style!r} has no key"
                     for style in sorted(styles - keyed_styles)]
    return problems
