"""Field figures: a field's class map, with paths walked over it and camera views beside it
(``semloco render --field``), and every run of a ``semloco bench field`` report over its map."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch

from semloco.bench.field_results import FieldReport
from semloco.bench.figures.base import new_figure, terrain_colors
from semloco.terrain.field import FieldSpec


def draw_field_map(ax: Axes, field: FieldSpec, paths: Mapping[str, np.ndarray] | None = None) -> None:
    """Draw ``field``'s class cells, start, goal and ``paths`` (label → ``(n, 2)`` x, y in m)
    on ``ax``, with a legend of classes and paths."""
    names = field.terrains()
    colors = terrain_colors(names)
    rgb = np.array([colors[n] for n in names])[field.class_index]
    sx, sy = field.size_m
    ax.imshow(rgb, origin="lower", extent=(0.0, sx, 0.0, sy), interpolation="nearest", alpha=0.85)
    x0, y0 = field.start_xy_m
    heading = field.start_heading_rad
    ax.annotate(
        "",
        xy=(x0 + 1.5 * math.cos(heading), y0 + 1.5 * math.sin(heading)),
        xytext=(x0, y0),
        arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.5},
    )
    ax.plot([x0], [y0], "o", color="white", mec="black", ms=7, label="start")
    gx, gy = field.goal_xy_m
    ax.add_patch(Circle((gx, gy), field.goal_radius_m, fill=False, ec="black", lw=1.2, ls="--"))
    ax.plot([gx], [gy], "*", color="gold", mec="black", ms=13, label="goal")
    for k, (label, xy) in enumerate((paths or {}).items()):
        xy = np.asarray(xy, float)
        ax.plot(xy[:, 0], xy[:, 1], lw=1.8, color=f"C{k}", label=label)
    add_field_legend(ax, field)
    ax.set_xlim(0.0, sx)
    ax.set_ylim(0.0, sy)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(field.name)


def add_field_legend(ax: Axes, field: FieldSpec, fontsize: float | None = None) -> None:
    """A legend right of ``ax``: a patch per class of ``field``, then every labelled artist."""
    colors = terrain_colors(field.terrains())
    handles = [Patch(facecolor=colors[n], edgecolor="0.3", label=n) for n in field.terrains()]
    ax.legend(
        handles=handles + ax.get_legend_handles_labels()[0], loc="upper left", bbox_to_anchor=(1.01, 1.0),
        fontsize=fontsize,
    )  # fmt: skip


def field_map_figure(
    field: FieldSpec,
    paths: Mapping[str, np.ndarray] | None = None,
    views: Sequence[tuple[str, np.ndarray]] = (),
) -> Figure:
    """A field's map (with ``paths``) and, below it, camera ``views`` (title, ``(H, W, 3)`` uint8)."""
    sx, sy = field.size_m
    map_h = 6.0 * sy / sx + 0.8
    fig = new_figure(8.5, map_h + (2.6 if views else 0.0))
    if views:
        top, bottom = fig.subfigures(2, 1, height_ratios=[map_h, 2.6])
    else:
        top, bottom = fig, None
    draw_field_map(top.add_subplot(1, 1, 1), field, paths)
    if bottom is not None:
        for k, (title, image) in enumerate(views):
            ax = bottom.add_subplot(1, len(views), k + 1)
            ax.imshow(image)
            ax.set_title(title, fontsize=9)
            ax.set_axis_off()
    return fig


def field_paths_figure(
    report: FieldReport, fields: Mapping[str, FieldSpec], label: Callable[[str], str] = str
) -> Figure:
    """One map per field with every run's true path, one colour per policy (seed 0 solid, the
    others dashed), and a cross where a run failed."""
    names = list(report.fields)
    heights = [6.0 * fields[n].size_m[1] / fields[n].size_m[0] + 0.9 for n in names]
    fig = new_figure(8.5, sum(heights))
    axes = fig.subplots(len(names), 1, squeeze=False, height_ratios=heights)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        draw_field_map(ax, fields[name])
        for k, policy in enumerate(report.policies):
            for run in (r for r in report.runs if r.field == name and r.policy == policy):
                style = "-" if run.seed == 0 else "--"
                ax.plot(
                    run.path_x_m, run.path_y_m, style, color=f"C{k}", lw=1.4,
                    label=label(policy) if run.seed == 0 else None,
                )  # fmt: skip
                fx = [f.x_m for f in run.failure_log]
                fy = [f.y_m for f in run.failure_log]
                ax.plot(fx, fy, "x", color=f"C{k}", ms=6, mew=1.5)
        add_field_legend(ax, fields[name], fontsize=8)
    return fig
