"""The readability check (motorloop.figures.style.layout_problems) on figures built with one
known problem each, and on their fixed versions, which it must pass."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from motorloop.figures.style import (colour_key, grouped_bars, index_colours, key_line,
                                     layout_problems, legend_outside, new_figure, score_limits,
                                     styled)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


@styled
def _panel(n_cols=1):
    """A figure of labelled, empty panels in the project style, and its first axes."""
    fig, axes = new_figure(1, n_cols, panel_size=(4.0, 3.0))
    for ax in axes.ravel():
        ax.set_xlabel("time (s)")
        ax.set_ylabel("rate (Hz)")
    return fig, axes[0, 0]


def _line(ax, **style):
    return ax.plot([0.0, 1.0], [0.0, 1.0], **style)[0]


def _matching(problems, *words):
    return [p for p in problems if all(w in p for w in words)]


# ------------------------------------------------------------------------- clean figures


def test_a_labelled_line_and_a_keyed_bar_chart_have_no_problems():
    fig, axes = styled(new_figure)(1, 2, panel_size=(3.5, 3.0))
    ax = axes[0, 0]
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)")
    styled(grouped_bars)(axes[0, 1], [[1.0, 2.0], [3.0, 4.0]], ["seen", "unseen"],
                         ["model a", "model b"], "R²")
    assert layout_problems(fig) == []


# ------------------------------------------------------------------------- size, text


def test_a_low_resolution_narrow_figure_is_flagged():
    fig, ax = _panel()
    fig.set_dpi(100)
    fig.set_size_inches(2.4, 2.2)
    problems = layout_problems(fig)
    assert _matching(problems, "100 dpi")
    assert _matching(problems, "2.40 in wide")


def test_text_off_the_canvas_is_flagged_and_text_on_it_is_not():
    fig, ax = _panel()
    _line(ax)
    fig.text(1.02, 0.5, "off to the right")
    fig.suptitle("inside")  # the layout makes room for it
    problems = layout_problems(fig)
    assert _matching(problems, "'off to the right'", "outside the canvas")
    assert not _matching(problems, "'inside'")


def test_small_text_is_flagged():
    fig, ax = _panel()
    _line(ax)
    ax.set_title("tiny", fontsize=5)
    assert _matching(layout_problems(fig), "title", "5 pt")


def _crowded_ticks(ax, rotation):
    names = [f"condition {k}" for k in range(8)]
    _line(ax)
    ax.set_xlim(-0.5, 7.5)
    ax.set_xticks(np.arange(8), names, rotation=rotation, ha="right" if rotation else "center",
                  rotation_mode="anchor")


def test_tick_labels_running_into_each_other_are_flagged():
    fig, ax = _panel()
    _crowded_ticks(ax, rotation=0)
    assert _matching(layout_problems(fig), "x tick label 'condition 0' overlaps",
                     "x tick label 'condition 1'")


def test_slanted_tick_labels_whose_upright_boxes_overlap_are_not_flagged():
    fig, ax = _panel()
    _crowded_ticks(ax, rotation=45)
    fig.canvas.draw()
    labels = ax.get_xticklabels()
    # the axis-aligned boxes of neighbours overlap, the slanted text does not
    assert labels[0].get_window_extent().overlaps(labels[1].get_window_extent())
    assert not _matching(layout_problems(fig), "tick label")


def test_a_title_dropped_onto_the_tick_labels_is_flagged():
    fig, ax = _panel()
    _line(ax)
    ax.set_title("x label", y=-0.06, va="top")  # a title dropped onto the tick labels
    assert _matching(layout_problems(fig), "title overlaps", "x tick label")


# ------------------------------------------------------------------------- legends


def test_a_legend_over_a_line_is_flagged_and_one_beside_the_axes_is_not():
    fig, ax = _panel()
    ax.plot([0, 1], [0.5, 0.5], label="flat")
    ax.plot([0, 1], [0, 1], label="rising")
    ax.legend(loc="center")
    assert _matching(layout_problems(fig), "legend of panel 1 covers Line2D")
    legend_outside(ax)
    assert not _matching(layout_problems(fig), "covers")


def test_a_line_crossing_the_legend_between_two_points_is_flagged():
    fig, ax = _panel()
    ax.plot([0, 1], [0, 1], label="two points")
    ax.plot([0, 1], [1, 0], label="other")
    ax.legend(loc="center")  # no point inside, the segments cross it
    assert _matching(layout_problems(fig), "covers Line2D")


def test_a_legend_over_bars_is_flagged():
    fig, ax = _panel()
    ax.bar([0, 1, 2], [1.0, 1.0, 1.0], width=1.0, label="tall")
    ax.bar([3], [0.1], label="short")
    ax.legend(loc="center left")
    assert _matching(layout_problems(fig), "covers Rectangle")


def test_a_legend_over_scatter_points_is_flagged():
    fig, ax = _panel()
    ax.scatter([0.5], [0.5], label="centre")
    ax.scatter([0.0, 1.0], [0.0, 1.0], label="corners")
    ax.legend(loc="center")
    assert _matching(layout_problems(fig), "covers PathCollection")


def test_a_legend_over_a_reference_line_across_the_axes_is_not_flagged():
    fig, ax = _panel()
    ax.plot([0, 1], [0, 0.2], label="data")
    ax.axhline(0.5, color="0.6", ls="--", label="chance")
    ax.legend(loc="center")
    assert not _matching(layout_problems(fig), "covers")


# ------------------------------------------------------------------------- limits, labels


def test_a_bar_beyond_the_axis_limits_is_flagged_and_score_limits_bring_it_in():
    fig, ax = _panel()
    values = np.array([0.4, -1.87])
    ax.bar([0, 1], values, label="R²")
    ax.set_ylim(-0.2, 1.0)
    assert _matching(layout_problems(fig), "ends at -1.87", "outside the y limits")
    score_limits(ax, values)
    assert not _matching(layout_problems(fig), "outside the y limits")


def test_scatter_points_beyond_the_axis_limits_are_flagged():
    fig, ax = _panel()
    ax.scatter([0.5, 3.0], [0.5, 0.5])
    ax.set_xlim(0, 1)
    assert _matching(layout_problems(fig), "1 points of PathCollection outside")


def test_a_data_axis_without_a_label_is_flagged_but_a_category_axis_is_not():
    fig, ax = _panel()
    ax.bar([0, 1], [1.0, 2.0])
    ax.set_xticks([0, 1], ["reaching", "cycling"])
    ax.set_xlabel("")
    ax.set_ylabel("")
    problems = layout_problems(fig)
    assert _matching(problems, "no y label")
    assert not _matching(problems, "no x label")


def test_an_axis_with_its_ticks_removed_still_needs_a_label():
    fig, ax = _panel()
    _line(ax)
    ax.set_yticks([])
    ax.set_ylabel("")
    assert _matching(layout_problems(fig), "no y label")


def test_a_three_d_axes_without_a_z_label_is_flagged():
    fig = styled(plt.figure)(figsize=(4, 3), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ax.plot([0, 1], [0, 1], [0, 1])
    ax.set_xlabel("x (a.u.)")
    ax.set_ylabel("y (a.u.)")
    assert _matching(layout_problems(fig), "no z label")


# ------------------------------------------------------------------------- keys


def test_two_colours_without_a_key_are_flagged_and_a_legend_keys_them():
    fig, ax = _panel()
    ax.plot([0, 1], [0, 1], color="tab:blue", label="model")
    ax.plot([0, 1], [1, 0], color="0.6", label="reference")
    assert _matching(layout_problems(fig), "no key for the colour of 2 artists")
    legend_outside(ax)
    assert layout_problems(fig) == []


def test_a_lone_colour_needs_no_key():
    fig, ax = _panel()
    ax.plot([0, 1], [0, 1], color="k")
    ax.plot([0, 1], [1, 0], color="k")
    assert layout_problems(fig) == []


def test_colours_keyed_by_a_colour_bar_need_no_legend():
    fig, ax = _panel()
    colours = index_colours(4)
    for k, colour in enumerate(colours):
        ax.plot([0, 1], [k, k + 1], color=colour)
    assert _matching(layout_problems(fig), "no key for the colour of 4 artists")
    styled(colour_key)(ax, colours, ["a", "b", "c", "d"], "condition")
    assert layout_problems(fig) == []


def test_a_line_style_without_a_key_is_flagged():
    fig, ax = _panel()
    _line(ax, color="k", label="recorded")
    _line(ax, color="k", ls="--")
    legend_outside(ax)
    assert _matching(layout_problems(fig), "line style '--' has no key")
    legend_outside(ax, handles=[key_line("recorded", color="k"),
                                key_line("model", color="k", ls="--")])
    assert layout_problems(fig) == []


def test_a_colour_bar_without_a_label_is_flagged():
    fig, ax = _panel()
    points = ax.scatter([0, 1], [0, 1], c=[0.0, 1.0])
    fig.colorbar(points, ax=ax)
    assert _matching(layout_problems(fig), "colour bar without a label")


# ------------------------------------------------------------------------- helpers


def test_grouped_bars_draw_each_interval_from_its_lower_to_its_upper_end():
    fig, ax = _panel()
    values = np.array([[1.0, 2.0], [3.0, 4.0]])
    low, high = values - [[0.5, 0.1], [0.2, 0.3]], values + [[0.25, 0.4], [0.6, 0.05]]
    styled(grouped_bars)(ax, values, ["a", "b"], ["x", "y"], "score", errors=[low, high])
    bars = [c for c in ax.containers if hasattr(c, "errorbar")]
    for member, container in enumerate(bars):
        segments = container.errorbar.lines[2][0].get_segments()
        ends = np.array([[seg[0][1], seg[1][1]] for seg in segments])
        np.testing.assert_allclose(ends, np.stack([low[:, member], high[:, member]], 1))
    assert layout_problems(fig) == []
