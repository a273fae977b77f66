"""Plots and the one-page HTML report of a monitoring run (ROS-free; matplotlib Agg).

Every figure takes plain arrays in SI units and writes one PNG; the report page
links them beside the damage tables, so it opens from disk with no server.
"""
from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

KN = 1e3
MPA = 1e6


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_forces(time_s, contact_n, primary_n, secondary_n, path: Path, title: str) -> Path:
    """Wheel-rail contact and suspension forces against time (cf. thesis figures 8.1, 8.2)."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for axis, forces, name in zip(axes, (contact_n, primary_n, secondary_n),
                                  ("wheel-rail contact", "primary suspension", "secondary suspension")):
        forces = np.atleast_2d(np.asarray(forces).T).T
        for j in range(forces.shape[1]):
            axis.plot(time_s, forces[:, j] / KN, lw=0.8, label=f"{j + 1}")
        axis.set_ylabel(f"{name} [kN]")
        axis.grid(alpha=0.3)
        axis.legend(loc="upper right", fontsize=7, ncol=4, title="wheelset" if name.startswith("wheel") else None)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    return _save(fig, path)


def _curves(x, columns, labels, xlabel: str, ylabel: str, path: Path, title: str, lw: float) -> Path:
    """One line per column of ``columns`` (n_x, n_curves) against ``x``, labelled."""
    fig, axis = plt.subplots(figsize=(9, 3.5))
    columns = np.atleast_2d(np.asarray(columns).T).T
    for j, label in enumerate(labels):
        axis.plot(x, columns[:, j], lw=lw, label=label)
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.set_title(title)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=7)
    return _save(fig, path)


def plot_stress(time_s, stress_pa, labels, path: Path, title: str) -> Path:
    """Stress history at the worst hotspots."""
    return _curves(time_s, np.asarray(stress_pa) / MPA, labels, "time [s]", "stress [MPa]", path, title, 0.8)


def plot_rainflow_histogram(ranges_pa, means_pa, counts, path: Path, title: str) -> Path:
    """Rainflow matrix: counted cycles binned by range and mean (counts as colour, log scale)."""
    fig, axis = plt.subplots(figsize=(6, 4.5))
    ranges_pa, means_pa, counts = (np.asarray(a, float) for a in (ranges_pa, means_pa, counts))
    if counts.size:
        hist, x_edges, y_edges = np.histogram2d(means_pa / MPA, ranges_pa / MPA, bins=30, weights=counts)
        mesh = axis.pcolormesh(x_edges, y_edges, np.ma.masked_equal(hist.T, 0),
                               norm=matplotlib.colors.LogNorm(), cmap="viridis")
        fig.colorbar(mesh, ax=axis, label="cycles")
    axis.set_xlabel("mean stress [MPa]")
    axis.set_ylabel("stress range [MPa]")
    axis.set_title(title, fontsize=9)  # 6 in wide: the hotspot name must fit
    return _save(fig, path)


def plot_sn_curve(amplitudes_pa, cycles_to_failure, counted_amplitudes_pa, counted_cycles,
                  path: Path, title: str, endurance_limit_pa: float | None = None) -> Path:
    """The S-N curve (amplitude vs cycles to failure) with the counted cycles' amplitudes.

    ``endurance_limit_pa``: the model's Se (``SNCurve.endurance_limit_pa``), drawn and
    labelled with its own value (not a grid point's) when life is infinite below it.
    """
    fig = sn_curve_figure(amplitudes_pa, cycles_to_failure, counted_amplitudes_pa, counted_cycles, title,
                          endurance_limit_pa)
    return _save(fig, path)


def sn_curve_figure(amplitudes_pa, cycles_to_failure, counted_amplitudes_pa, counted_cycles, title: str,
                    endurance_limit_pa: float | None = None):
    """The figure of :func:`plot_sn_curve` (not saved)."""
    fig, axis = plt.subplots(figsize=(6, 4.5))
    cycles_to_failure = np.asarray(cycles_to_failure, float)
    amplitudes_pa = np.asarray(amplitudes_pa, float)
    finite = np.isfinite(cycles_to_failure)
    axis.loglog(cycles_to_failure[finite], amplitudes_pa[finite] / MPA, "k-", label="S-N curve")
    if endurance_limit_pa is not None and finite.any():  # infinite life below the endurance limit
        limit = endurance_limit_pa / MPA
        axis.hlines(limit, cycles_to_failure[finite].max(), 1e9, colors="k", linestyles="--",
                    label=f"endurance limit Se = {limit:.2f} MPa: infinite life below")
    floor_mpa = 0.1
    counted_amplitudes_pa = np.asarray(counted_amplitudes_pa, float)
    if counted_amplitudes_pa.size:
        order = np.argsort(counted_amplitudes_pa)[::-1]
        cumulative = np.cumsum(np.asarray(counted_cycles, float)[order])
        keep = counted_amplitudes_pa[order] / MPA >= floor_mpa
        axis.loglog(cumulative[keep], counted_amplitudes_pa[order][keep] / MPA, "C3.", ms=3,
                    label=f"counted cycles >= {floor_mpa} MPa (cumulative, largest first)")
    axis.set_xlabel("cycles")
    axis.set_ylabel("equivalent fully reversed amplitude [MPa]")
    axis.set_title(title, fontsize=9)  # 6 in wide: the hotspot name must fit
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return fig


def plot_damage_over_distance(distance_m, damage, labels, path: Path, title: str) -> Path:
    """Accumulated Miner damage of the worst hotspots against distance travelled."""
    return _curves(np.asarray(distance_m) / 1e3, damage, labels, "distance [km]", "damage D [-]", path, title, 1.0)


def frame_colours(lives, no_failure: float):
    """(RGBA per value, norm, colour map) of the frame pictures: log10 of ``lives`` from the
    shortest (at least 1) up to ``no_failure`` (longer lives in the top colour), infinite or
    NaN lives grey."""
    lives = np.asarray(lives, float)
    finite = np.isfinite(lives)
    low = np.log10(max(lives[finite].min(), 1.0)) if finite.any() else 0.0
    top = np.log10(no_failure)
    norm = matplotlib.colors.Normalize(vmin=min(np.floor(low), top - 1), vmax=top, clip=True)
    cmap = matplotlib.colormaps["turbo_r"]
    colour = np.where(finite[:, None], cmap(norm(np.log10(np.where(finite, np.maximum(lives, 1.0), 1.0)))),
                      matplotlib.colors.to_rgba("0.85"))
    return colour, norm, cmap


def plot_frame_life(corners_m, passes, hotspot_m, views, path: Path, title: str, no_failure: float = 1e6,
                    quantity: str = "passes to failure", beyond: str = "no failure", marker: str = "hotspot") -> Path:
    """The frame's elements as filled polygons coloured by log10 passes to failure (cf. thesis Fig. 8.3 / 8.4).

    ``corners_m`` (n, k, 3): polygon corners [m] (an element, or a face of a solid one); ``passes``
    (n,): passes to failure (or another life: ``quantity``, e.g. remaining life [km]), coloured from
    the fewest up to ``no_failure`` (lives beyond it in the top colour: ``beyond``, no failure in
    the thesis's sense; infinite lives grey, :func:`frame_colours`); ``hotspot_m``: the point marked
    with a cross (``marker``). ``views``: (name, direction towards the viewer, boolean mask of the
    polygons drawn) per panel; each panel is an orthographic projection drawn back to front
    (painter's algorithm), so nearer walls hide farther ones.
    """
    from matplotlib.collections import PolyCollection

    corners = np.asarray(corners_m, float)
    colour, norm, cmap = frame_colours(passes, no_failure)
    fig, axes = plt.subplots(1, len(views), figsize=(6.5 * len(views), 5.5), squeeze=False)
    for axis, (name, direction, mask) in zip(axes[0], views):
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        up = np.array([0.0, 1.0, 0.0]) if abs(d[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
        right = np.cross(up, d)
        right /= np.linalg.norm(right)
        up = np.cross(d, right)
        chosen = np.flatnonzero(mask)
        order = chosen[np.argsort(corners[chosen].mean(axis=1) @ d)]  # farthest (smallest depth) first
        polygons = np.stack([corners[order] @ right, corners[order] @ up], axis=-1)
        axis.add_collection(PolyCollection(polygons, facecolors=colour[order], edgecolors="0.4", linewidths=0.1))
        h = np.asarray(hotspot_m, float)
        axis.plot(h @ right, h @ up, "x", color="k", ms=14, mew=2.5, label=marker)
        axis.autoscale_view()
        axis.set_aspect("equal")
        axis.set_title(name, fontsize=9)
        axis.set_xticks([])
        axis.set_yticks([])
        axis.legend(loc="lower right", fontsize=8)
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes[0].tolist(), shrink=0.8)
    bar.set_label(f"log10 {quantity}\n(top colour: beyond {no_failure:.0e}, {beyond}; grey: infinite)")
    fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


@dataclass
class ReportSection:
    """One part of the report: a heading, notes (paragraphs separated by blank lines), a table
    (header + rows of strings; none if the header is empty), figures."""

    title: str
    header: list[str]
    rows: list[list[str]]
    figures: list[Path] = field(default_factory=list)
    notes: str = ""


def write_html_report(sections: list[ReportSection], path: Path, title: str) -> Path:
    """A single self-contained page (figures referenced relative to the page)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             "<style>body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}"
             "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
             "text-align:right}th{background:#eee}img{max-width:100%;display:block;margin:.5em 0}</style>"
             "</head><body>", f"<h1>{html.escape(title)}</h1>"]
    for section in sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        parts += [f"<p>{html.escape(paragraph)}</p>" for paragraph in section.notes.split("\n\n") if paragraph]
        if section.header:
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in section.header) + "</tr>")
            for row in section.rows:
                parts.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>")
            parts.append("</table>")
        for figure in section.figures:
            rel = Path(figure).resolve().relative_to(path.parent.resolve())
            parts.append(f"<img src='{html.escape(str(rel))}' alt='{html.escape(rel.stem)}'>")
    parts.append("</body></html>")
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
