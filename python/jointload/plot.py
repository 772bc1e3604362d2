"""Plots of unique contributions (needs matplotlib: ``pip install 'jointload[plot]'``).

matplotlib is imported when a plot is made, never by ``import jointload``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from jointload import Induced, InverseDynamics

__all__ = ["plot_contributions"]

Component = Literal["torque", "force_x", "force_y", "compression", "shear", "muscle_torque"]

_UNITS = {
    "torque": "N·m",
    "muscle_torque": "N·m",
    "force_x": "N",
    "force_y": "N",
    "compression": "N",
    "shear": "N",
}


def _matplotlib() -> Any:
    try:
        import matplotlib
    except ImportError as e:
        raise ImportError(
            "jointload.plot needs matplotlib: pip install 'jointload[plot]' (or pip install matplotlib)"
        ) from e
    return matplotlib


def _columns(table: Any) -> tuple[list[str], NDArray[np.float64]]:
    """(column names, (N, K) values) of a contributions_table, DataFrame or structured array."""
    if isinstance(table, np.ndarray):
        names = list(table.dtype.names or ())
        values = np.column_stack([table[name] for name in names]) if len(table) else np.zeros((0, len(names)))
        return names, values.astype(np.float64, copy=False)
    return [str(c) for c in table.columns], table.to_numpy(dtype=np.float64)


def _describe(res: InverseDynamics | Induced, k: int, component: str, on: str) -> tuple[str, str]:
    """(y-axis label, title) for joint k."""
    bodies = list(res.body_names)  # base, then links
    between = f" ({bodies[k - 1]}–{bodies[k]})" if len(bodies) > k else ""
    side = ""
    if component in ("compression", "shear") and len(bodies) > k:
        side = f" on {bodies[k] if on == 'distal' else bodies[k - 1]}"
    what = {
        "torque": "joint torque",
        "muscle_torque": "muscle torque",
        "force_x": "joint force x (world, on the proximal body)",
        "force_y": "joint force y (world, on the proximal body)",
        "compression": "compression",
        "shear": "shear",
    }[component]
    kind = "Induced contributions" if type(res).__name__ == "Induced" else "Contributions"
    joint = list(res.joint_names)[k - 1]
    named = f"the {joint} (joint {k}{between})" if joint != bodies[k] else f"joint {k}{between}"
    return f"{what}{side} ({_UNITS[component]})", f"{kind} to the {what}{side} at {named}"


def plot_contributions(
    res: InverseDynamics | Induced,
    joint: int | str,
    component: Component,
    ax: Axes | None = None,
    time: ArrayLike | None = None,
    on: Literal["distal", "proximal"] = "distal",
    frame_angle: float | None = None,
    top: int | None = None,
    xlabel: str | None = None,
) -> Axes:
    """Stacked contributions of each source to one joint output over the samples.

    res: a result of ``Chain.inverse_dynamics(..., contributions=True)`` or of
    ``Chain.induced(...)`` with a 1-D batch (one axis of samples, e.g. time); other batch shapes
    raise ValueError (slice the inputs). joint, component: as ``res.contributions_table``
    ("torque", "force_x", "force_y", "compression", "shear" or "muscle_torque"; an induced
    result has the four force components only); on and frame_angle are used for "compression"
    and "shear" only. ax: the Axes to draw on (a new figure when None). time: (N,) x values,
    in s (default: the sample index), or whatever the axis is (% of the cycle, a joint angle):
    say so with xlabel (default "time (s)" with time, "sample" without). top: keep the `top` sources of largest peak |value| and
    lump the others into "other" (default: every source).

    At each sample the positive parts are stacked upward from 0 and the negative parts
    downward, one colour per source (largest peak first); the total (the output itself) is the
    black line, so the stacks' net height equals it. Sources that are exactly 0 over the whole
    motion (e.g. a muscle that does not span the joint) are left out of the legend. Returns the
    Axes.
    """
    shape = tuple(res.batch_shape)
    if len(shape) != 1:
        raise ValueError(
            f"plot_contributions: expected a result with a 1-D batch (samples,), found batch shape {shape}; "
            "plot one row at a time (e.g. run inverse_dynamics on that row)"
        )
    if component not in _UNITS:
        raise ValueError(f"component: expected one of {', '.join(map(repr, _UNITS))}, found {component!r}")
    if top is not None and (not isinstance(top, (int, np.integer)) or top < 1):
        raise ValueError(f"top: expected None or an integer >= 1, found {top!r}")
    link_frame = component in ("compression", "shear")
    extra: dict[str, Any] = {"on": on, "frame_angle": frame_angle} if link_frame else {}
    # Both results take these components (an induced one refuses the torques with an InputError).
    table_of: Any = res.contributions_table
    names, values = _columns(table_of(joint, component, **extra))
    labels, parts, total = names[:-1], values[:, :-1], values[:, -1]
    n = len(total)
    if time is None:
        x = np.arange(n, dtype=np.float64)
        xlabel = "sample" if xlabel is None else xlabel
    else:
        x = np.asarray(time, dtype=np.float64)
        if x.shape != (n,):
            raise ValueError(f"time: expected shape ({n},) (one value per sample), found shape {x.shape}")
        xlabel = "time (s)" if xlabel is None else xlabel
    mpl = _matplotlib()

    peak = np.max(np.abs(parts), axis=0, initial=0.0)
    order = [int(i) for i in np.argsort(-peak, kind="stable") if peak[i] > 0.0]
    shown = [(labels[i], parts[:, i]) for i in order]
    if top is not None and len(shown) > top:
        rest = np.sum([p for _, p in shown[top:]], axis=0)
        shown = shown[:top] + [(f"other ({len(shown) - top} sources)", rest)]

    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(9.0, 5.0), layout="constrained")
    colours = mpl.colormaps["tab20" if len(shown) > 10 else "tab10"]
    up = np.zeros(n)
    down = np.zeros(n)
    for i, (label, p) in enumerate(shown):
        colour = colours(i % colours.N)
        pos, neg = np.clip(p, 0.0, None), np.clip(p, None, 0.0)
        ax.fill_between(x, up, up + pos, color=colour, alpha=0.85, linewidth=0, label=label)
        ax.fill_between(x, down, down + neg, color=colour, alpha=0.85, linewidth=0)
        up, down = up + pos, down + neg
    ax.plot(x, total, color="black", linewidth=2.0, label="total")
    ax.axhline(0.0, color="0.4", linewidth=0.6)
    k = joint if isinstance(joint, (int, np.integer)) else None
    if k is None:
        # A joint's name, or a link's (its proximal joint); the table accepted it.
        names = list(res.joint_names)
        k = names.index(str(joint)) + 1 if str(joint) in names else list(res.body_names).index(str(joint))
    ylabel, title = _describe(res, int(k), component, on)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if n:
        ax.set_xlim(float(x[0]), float(x[-1]))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    return ax
