"""The failure timeline of ``semloco bench explain``: the last seconds before one failure."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from semloco.bench.fall_rules import CONE_EDGE_TOL, LEG_MODES, LEGS, SLIP_SPEED_MPS, Diagnosis, Timeline

_LEG_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
_MODE_COLORS = {
    "swing": "#f7f7f7",
    "stance": "#c7c7c7",
    "early_contact": "#98df8a",
    "lost_contact": "#ffbb78",
}
_PANELS = ("trunk", "velocity", "legs", "load", "slip", "motors", "mpc", "skill")


def failure_timeline_figure(tl: Timeline, diagnosis: Diagnosis, title: str = "") -> Figure:
    """One failure's timeline: trunk height and tilt, true against estimated velocity, each
    leg's mode with its true and sensed contact, foot loads, slip speeds, torques against the
    envelope, the MPC's status and the commanded skill; every triggered rule is a vertical
    line at its onset (the root cause's in red), time in seconds before the failure.

    Parameters
    ----------
    tl : the replayed record (`semloco.bench.replay.Replay.timeline`).
    diagnosis : its rules (`semloco.bench.fall_rules.diagnose`).
    title : the figure's title (default: the failure and its cause).
    """
    # fixed margins, not `new_figure`'s constrained layout: sixteen axes cost it a second a save
    fig = Figure(figsize=(10.0, 14.0))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=0.91, top=0.95, bottom=0.04, hspace=0.12)
    axes = fig.subplots(len(_PANELS), 1, sharex=True, height_ratios=(1, 1, 1.3, 1, 1, 1, 0.8, 0.8))
    t = tl.t_s - tl.failure_t_s
    _trunk(axes[0], t, tl)
    _velocity(axes[1], t, tl)
    _legs(axes[2], t, tl)
    _loads(axes[3], t, tl)
    _slips(axes[4], t, tl)
    _motors(axes[5], t, tl)
    _mpc(axes[6], t, tl)
    _skill(axes[7], t, tl)
    _mark_rules(axes, tl, diagnosis)
    axes[-1].set_xlabel("time before the failure (s)")
    where = f" at x = {tl.x_m:.2f} m" if tl.x_m is not None else ""
    fig.suptitle(
        title
        or f"{tl.kind} on {tl.terrain or 'unknown terrain'}{where}, t = {tl.failure_t_s:.2f} s: "
        f"{tl.reason}\nroot cause: {diagnosis.cause.replace('_', ' ')}",
        fontsize=10,
    )
    return fig


def _trunk(ax, t, tl: Timeline) -> None:
    ax.plot(t, tl.height_m, color="k", lw=1.2, label="height (true)")
    ax.plot(t, tl.height_est_m, color="tab:blue", lw=1.0, ls="--", label="height (estimated)")
    ax.set_ylabel("trunk (m)")
    tilt = ax.twinx()
    tilt.plot(t, tl.tilt_deg, color="tab:red", lw=1.0, label="tilt")
    tilt.plot(t, tl.attitude_error_deg, color="tab:purple", lw=0.8, ls=":", label="attitude error")
    tilt.set_ylabel("degrees")
    _legend(ax, tilt)


def _velocity(ax, t, tl: Timeline) -> None:
    for axis, name, color in ((0, "x", "k"), (1, "y", "tab:gray")):
        ax.plot(t, tl.v_true_mps[:, axis], color=color, lw=1.2, label=f"v{name} true")
        ax.plot(t, tl.v_est_mps[:, axis], color=color, lw=0.9, ls="--", label=f"v{name} estimated")
    ax.plot(t, tl.skill[:, 0], color="tab:green", lw=1.0, ls=":", label="commanded speed")
    ax.set_ylabel("velocity (m/s)")
    _legend(ax)


def _legs(ax, t, tl: Timeline) -> None:
    """A lane per leg: its mode as the background, true contact (black) and sensed (blue)."""
    for leg in range(len(LEGS)):
        base = 3 - leg
        for code, mode in enumerate(LEG_MODES):
            on = tl.leg_mode[:, leg] == code
            if on.any():
                ax.fill_between(t, base, base + 0.9, where=on, color=_MODE_COLORS[mode], step="post", lw=0)
        true_on = tl.foot_force_n[:, leg] > 1.0
        sensed_on = tl.sensed_force_n[:, leg] > tl.contact_force_threshold_n
        ax.fill_between(t, base + 0.5, base + 0.85, where=true_on, color="k", step="post", lw=0)
        ax.fill_between(t, base + 0.1, base + 0.4, where=sensed_on, color="tab:blue", step="post", lw=0)
    ax.set_yticks([3.45 - leg for leg in range(len(LEGS))], LEGS)
    ax.set_ylim(0, 4)
    ax.set_ylabel("legs")
    handles = [Patch(color=c, label=m.replace("_", " ")) for m, c in _MODE_COLORS.items()]
    handles += [Patch(color="k", label="true contact"), Patch(color="tab:blue", label="sensed contact")]
    ax.legend(handles=handles, loc="upper left", fontsize=6, ncol=6, framealpha=0.8)


def _loads(ax, t, tl: Timeline) -> None:
    for leg, name in enumerate(LEGS):
        c = _LEG_COLORS[leg]
        ax.plot(t, tl.foot_force_n[:, leg], color=c, lw=1.0, label=f"{name} true")
        ax.plot(t, tl.sensed_force_n[:, leg], color=c, lw=0.7, ls=":", label=f"{name} sensed")
        walls = np.maximum(tl.wall_force_n[:, leg], tl.squeeze_n[:, leg])
        held = walls > 1.0
        if held.any():
            ax.scatter(t[held], walls[held], color=c, marker="x", s=8, lw=0.8)
    top = np.nanpercentile(tl.foot_force_n, 99.5) if tl.foot_force_n.size else 1.0
    ax.set_ylim(0, max(150.0, 1.2 * float(top)))
    ax.set_ylabel("foot load (N)\nx: wall / squeeze")
    _legend(ax, ncol=4)


def _slips(ax, t, tl: Timeline) -> None:
    for leg, name in enumerate(LEGS):
        loaded = tl.foot_force_n[:, leg] > 20.0
        ax.plot(t, np.where(loaded, tl.slip_mps[:, leg], np.nan), color=_LEG_COLORS[leg], lw=1.0, label=name)
        caught = tl.drag_caught[:, leg]
        if caught.any():
            ax.scatter(t[caught], np.zeros(caught.sum()), color=_LEG_COLORS[leg], marker="|", s=20)
    ax.axhline(SLIP_SPEED_MPS, color="k", lw=0.6, ls="--")
    ax.set_ylabel("loaded foot\nspeed (m/s)\n| caught by stems")
    _legend(ax, ncol=4)


def _motors(ax, t, tl: Timeline) -> None:
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(tl.tau_nm) / tl.tau_limit_nm
    ratio = np.where(np.isfinite(ratio), ratio, 1.0)
    for leg, name in enumerate(LEGS):
        ax.plot(t, ratio[:, 3 * leg : 3 * leg + 3].max(axis=1), color=_LEG_COLORS[leg], lw=1.0, label=name)
    ax.axhline(1.0, color="k", lw=0.6, ls="--")
    ax.set_ylim(0, 1.15)
    ax.set_ylabel("|τ| / envelope\n(worst joint)")
    _legend(ax, ncol=4)


def _mpc(ax, t, tl: Timeline) -> None:
    f = np.nan_to_num(tl.mpc_force_n)
    fz = f[..., 2]
    edge = np.maximum(np.abs(f[..., 0]), np.abs(f[..., 1])) >= (1.0 - CONE_EDGE_TOL) * tl.friction_coef * fz
    ax.step(
        t,
        ((fz > 0) & edge).sum(axis=1),
        where="post",
        color="tab:orange",
        lw=1.0,
        label="feet on the cone edge",
    )
    ax.step(t, (fz > 0).sum(axis=1), where="post", color="tab:gray", lw=0.8, label="loaded feet")
    unsolved = tl.mpc_found == 0
    if unsolved.any():
        ax.scatter(
            t[unsolved], np.full(unsolved.sum(), 4.2), color="tab:red", marker="v", s=10, label="unsolved"
        )
    ax.set_ylim(-0.2, 4.6)
    ax.set_ylabel("MPC")
    if tl.mpc_iterations is None or not np.isfinite(tl.mpc_iterations).any():
        _legend(ax, ncol=3)
        return
    other = ax.twinx()
    other.step(
        t, tl.mpc_iterations, where="post", color="tab:purple", lw=0.6, alpha=0.7, label="QP iterations"
    )
    other.set_ylabel("iterations")
    other.set_ylim(bottom=0.0)
    _legend(ax, other, ncol=4)


def _skill(ax, t, tl: Timeline) -> None:
    ax.plot(t, tl.skill[:, 2], color="tab:brown", lw=1.0, label="SF (Hz)")
    ax.set_ylabel("SF (Hz)")
    other = ax.twinx()
    other.plot(t, 100.0 * tl.skill[:, 3], color="tab:olive", lw=1.0, label="SH (cm)")
    other.plot(t, 100.0 * tl.skill[:, 4], color="tab:cyan", lw=1.0, label="BH (cm)")
    other.set_ylabel("cm")
    _legend(ax, other, ncol=3)


def _mark_rules(axes, tl: Timeline, diagnosis: Diagnosis) -> None:
    root = diagnosis.root
    for hit in diagnosis.hits:
        x = hit.t_s - tl.failure_t_s
        is_root = hit is root
        for ax in axes:
            ax.axvline(
                x,
                color="tab:red" if is_root else "0.4",
                lw=1.4 if is_root else 0.7,
                ls="-" if is_root else "--",
            )
        label = f"{hit.rule.replace('_', ' ')}{' (' + hit.where + ')' if hit.where else ''}"
        axes[0].annotate(
            label, (x, 1.0), xycoords=("data", "axes fraction"), rotation=90, va="top", ha="right",
            fontsize=6, color="tab:red" if is_root else "0.25",
        )  # fmt: skip
    for ax in axes:
        ax.axvline(0.0, color="k", lw=1.0)
        ax.grid(True, lw=0.3, alpha=0.5)


def _legend(*axes, ncol: int = 2) -> None:
    handles, labels = [], []
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    if handles:
        axes[0].legend(handles, labels, loc="upper left", fontsize=6, ncol=ncol, framealpha=0.8)
