"""Preview pictures of simulated worlds with their trajectories (PNG bytes).

``render_preview`` draws a world's segments (glass light blue) and circles, the robot's path
(start marked), the walking people's tracks, and a scale bar; it returns PNG
bytes so that callers write them atomically (``dataset`` for the previews of
a data set, the ``preview`` command for a config's worlds).
"""

from __future__ import annotations

import io

from data_tools.sim.worlds import World

__all__ = ["render_preview"]


def render_preview(world: World, poses=None, people=None, title: str = "", max_inches: float = 6.0,
                   dpi: int = 80) -> bytes:
    """PNG of ``world`` with ``poses`` (N, 3) and ``people`` tracks (N, K, 3) drawn over it."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    x0, y0, x1, y1 = world.bounds
    pad = 0.5
    w, h = x1 - x0 + 2 * pad, y1 - y0 + 2 * pad
    scale = max_inches / max(w, h)
    fig = Figure(figsize=(max(2.5, w * scale), max(1.6, h * scale + 0.35)), dpi=dpi)
    ax = fig.add_axes([0.01, 0.01, 0.98, 0.98 - 0.3 / max(1.6, h * scale + 0.35)])
    if world.glass.any():  # glass panes light blue, over the opaque walls in black
        ax.add_collection(LineCollection(world.segments[~world.glass].reshape(-1, 2, 2), colors="k",
                                         linewidths=1.2))
        ax.add_collection(LineCollection(world.segments[world.glass].reshape(-1, 2, 2),
                                         colors="tab:cyan", linewidths=1.6))
    else:
        ax.add_collection(LineCollection(world.segments.reshape(-1, 2, 2), colors="k", linewidths=1.2))
    for cx, cy, r in world.circles:
        ax.add_patch(Circle((cx, cy), r, facecolor="0.55", edgecolor="k", linewidth=0.5))
    if people is not None and people.size:
        for k in range(people.shape[1]):
            ax.plot(people[:, k, 0], people[:, k, 1], color="tab:orange", alpha=0.5, linewidth=0.8)
            ax.add_patch(Circle(people[-1, k, :2], people[-1, k, 2], color="tab:orange", alpha=0.8))
    if poses is not None and len(poses):
        ax.plot(poses[:, 0], poses[:, 1], color="tab:blue", linewidth=1.0)
        ax.plot(poses[0, 0], poses[0, 1], "o", color="tab:green", markersize=5)
        ax.plot(poses[-1, 0], poses[-1, 1], "s", color="tab:red", markersize=4)
    # a scale bar of a round length in the lower left
    bar = 1.0 if w < 6 else (2.0 if w < 16 else 5.0)
    ax.plot([x0, x0 + bar], [y0 - pad * 0.3] * 2, color="k", linewidth=2)
    ax.text(x0 + bar + 0.2, y0 - pad * 0.3, f"{bar:g} m", ha="left", va="center", fontsize=7)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=8, y=0.995, va="top")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
