"""Plots of a sweep: the power-comfort and power-road-holding trade-offs, and the best designs.

A *design* is one combination of the swept parameters that are not
operating conditions (``condition = true`` in the sweep file).  Its metrics
are the means over the conditions it was run at; a design counts only when
every one of its runs succeeded.  Without conditions every run is a design.

The Pareto front: designs that no other design beats in harvested power
(more is better) and in the other metrics of the plot (less is better:
Wk-weighted acceleration, tire load ratio).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from shockfmu.errors import ParameterError
from shockfmu.sweep.spec import METRICS
from shockfmu.sweep.store import SPEC_FILE, read_runs

__all__ = ["best_designs", "designs", "pareto_front", "plot_sweep"]

_LABELS = {"P_avg": "harvested power", "P_peak": "peak power", "a_w": "Wk-weighted RMS accel.",
           "tire_load": "RMS dyn. tire load / static", "x_rms": "RMS travel",
           "x_peak": "peak travel", "v_rms": "RMS absorber velocity"}


def pareto_front(points, maximize):
    """Mask of the points no other point dominates.

    Parameters
    ----------
    points : array_like, shape (n, k)
        One row per point, one column per objective, each in its own unit
        (a mask does not depend on them) [-].
    maximize : sequence of bool, length k
        Per column: larger is better (``True``) or smaller is better.

    Returns
    -------
    ndarray of bool, shape (n,)
        ``True`` for the points on the front (a mask, no unit) [-].

    Examples
    --------
    >>> pareto_front([[1, 1], [2, 2], [2, 3], [0, 0]], [True, False]).tolist()
    [True, True, False, True]
    """
    p = np.asarray(points, dtype=float)
    sign = np.where(np.asarray(maximize), -1.0, 1.0)
    q = p * sign  # all columns: smaller is better
    n = len(q)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        no_worse = np.all(q <= q[i], axis=1)
        better = np.any(q < q[i], axis=1)
        if np.any(no_worse & better):
            keep[i] = False
    return keep


def _meta(out_dir, table):
    spec_file = Path(out_dir) / SPEC_FILE
    info = json.loads(spec_file.read_text(encoding="utf-8")) if spec_file.is_file() else {}
    units = dict(info.get("units", {}))
    for f in table.schema:
        if f.metadata and b"unit" in f.metadata:
            units.setdefault(f.name, f.metadata[b"unit"].decode())
    params = info.get("parameters") or [f.name for f in table.schema if "." in f.name]
    conditions = info.get("conditions")
    if conditions is None:
        md = table.schema.metadata or {}
        conditions = json.loads(md.get(b"conditions", b"[]"))
    metrics = [m for m in METRICS if m in table.column_names]
    return params, conditions, metrics, units


def designs(table, params, conditions, metrics):
    """Design -> mean metrics over its conditions (only designs whose runs all succeeded).

    Parameters
    ----------
    table : pyarrow.Table
        The runs, as :func:`shockfmu.sweep.store.read_runs` gives them.
    params : list of str
        Swept parameters (``unit.variable``).
    conditions : list of str
        The swept parameters that are operating conditions, not design choices:
        a design's metrics are averaged over them.
    metrics : list of str
        Metric columns to average.

    Returns
    -------
    list of dict
        Each: the design parameters, the mean metrics, ``runs`` (how many).
    """
    rows = table.to_pylist()
    design_params = [p for p in params if p not in conditions]
    groups = {}
    for r in rows:
        key = tuple(r.get(p) for p in design_params)
        groups.setdefault(key, []).append(r)
    out = []
    for key, rs in groups.items():
        if any(r["status"] != "ok" for r in rs):
            continue
        d = dict(zip(design_params, key))
        for m in metrics:
            vals = [r[m] for r in rs if r.get(m) is not None and math.isfinite(r[m])]
            d[m] = float(np.mean(vals)) if vals else float("nan")
        d["runs"] = len(rs)
        out.append(d)
    return out


def best_designs(out_dir, top=10):
    """The Pareto-optimal designs (power, comfort, tire load), by power, as a text table.

    Parameters
    ----------
    out_dir : str or Path
        Results folder of a sweep.
    top : int
        At most this many designs.

    Returns
    -------
    (list of dict, str)
        The designs and a Markdown table.
    """
    table = read_runs(out_dir)
    params, conditions, metrics, units = _meta(out_dir, table)
    ds = designs(table, params, conditions, metrics)
    objectives = [m for m in ("P_avg", "a_w", "tire_load") if m in metrics]
    ds = [d for d in ds if all(math.isfinite(d[m]) for m in objectives)]
    if not ds:
        return [], "no successful design to rank"
    if objectives:
        mask = pareto_front([[d[m] for m in objectives] for d in ds],
                            [m == "P_avg" for m in objectives])
        ds = [d for d, k in zip(ds, mask) if k]
    key = "P_avg" if "P_avg" in metrics else metrics[0]
    ds.sort(key=lambda d: -d[key])
    ds = ds[:top]
    design_params = [p for p in params if p not in conditions]
    cols = design_params + metrics + ["runs"]
    head = [f"{c} [{units.get(c, '1')}]" if c != "runs" else c for c in cols]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(cols)]
    for d in ds:
        lines.append("| " + " | ".join(f"{d[c]:.4g}" if isinstance(d[c], float) else str(d[c])
                                       for c in cols) + " |")
    note = (f"Pareto-optimal designs (most power, least {', '.join(objectives[1:]) or '-'}), "
            f"by {key}")
    if conditions:
        note += f"; metrics are means over {', '.join(conditions)}"
    return ds, note + ":\n\n" + "\n".join(lines)


def _log_axis(values):
    v = np.asarray([x for x in values if x is not None], dtype=float)
    return len(v) > 1 and np.all(v > 0) and v.max() / v.min() > 20.0


def plot_sweep(out_dir):
    """Draw ``pareto.png`` and ``parameters.png`` and write ``best.md`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Results folder of a sweep; the plots and the table are written there.

    Returns
    -------
    dict
        ``"pareto"``, ``"parameters"``, ``"best"`` -> path; ``"table"`` -> the
        best designs as text.

    Raises
    ------
    ParameterError
        When the folder holds no results or no successful run.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    table = read_runs(out_dir)
    params, conditions, metrics, units = _meta(out_dir, table)
    ok = table.filter(np.asarray([s == "ok" for s in table.column("status").to_pylist()]))
    if ok.num_rows == 0:
        raise ParameterError(f"{out_dir}: no successful run to plot "
                             f"({table.num_rows} failed)")
    if "P_avg" not in metrics:
        raise ParameterError(f"{out_dir}: the sweep kept no P_avg (harvested power) to plot")
    ds = designs(table, params, conditions, metrics)
    design_params = [p for p in params if p not in conditions]
    paths = {}

    def label(name):
        return f"{_LABELS.get(name, name)} [{units.get(name, '1')}]"

    others = [m for m in ("a_w", "tire_load") if m in metrics]
    if others and ds:
        fig, axes = plt.subplots(1, len(others), figsize=(5.5 * len(others), 4.4),
                                 squeeze=False)
        colour = design_params[0] if design_params else None
        cvals = np.asarray([d[colour] for d in ds], dtype=float) if colour else None
        norm = None
        if colour is not None and _log_axis(cvals):
            norm = matplotlib.colors.LogNorm(vmin=cvals.min(), vmax=cvals.max())
        for ax, m in zip(axes[0], others):
            x = np.asarray([d[m] for d in ds])
            y = np.asarray([d["P_avg"] for d in ds])
            good = np.isfinite(x) & np.isfinite(y)
            sc = ax.scatter(x[good], y[good], c=cvals[good] if colour else None, cmap="viridis",
                            norm=norm, s=28, zorder=2, label="designs")
            front = pareto_front(np.column_stack([y[good], x[good]]), [True, False])
            fx, fy = x[good][front], y[good][front]
            order = np.argsort(fx)
            ax.plot(fx[order], fy[order], "-o", color="tab:red", mfc="none", ms=9, lw=1.2,
                    zorder=3, label="Pareto front")
            ax.set_xlabel(label(m))
            ax.set_ylabel(label("P_avg"))
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
            if colour:
                fig.colorbar(sc, ax=ax, label=f"{colour} [{units.get(colour, '1')}]")
        title = "harvested power against comfort and road holding"
        if conditions:
            title += f"\n(design means over {', '.join(conditions)})"
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        paths["pareto"] = out_dir / "pareto.png"
        fig.savefig(paths["pareto"], dpi=110)
        plt.close(fig)

    shown = [m for m in ("P_avg", "a_w", "tire_load") if m in metrics]
    rows = ok.to_pylist()
    fig, axes = plt.subplots(len(shown), len(params), figsize=(4.2 * len(params),
                                                              2.9 * len(shown)),
                             squeeze=False, sharex="col")
    for j, p in enumerate(params):
        xs = [r[p] for r in rows]
        log = _log_axis(xs)
        for i, m in enumerate(shown):
            ax = axes[i][j]
            ys = [r[m] for r in rows]
            ax.scatter(xs, ys, s=10, color="0.6", zorder=1, label="runs")
            uniq = sorted(set(xs))
            if len(uniq) < len(xs):  # a listed parameter: the mean over everything else
                means = [np.nanmean([y for x, y in zip(xs, ys) if x == u and y is not None])
                         for u in uniq]
                ax.plot(uniq, means, "-o", color="tab:blue", ms=4, zorder=2,
                        label="mean over the others")
            if log:
                ax.set_xscale("log")
            ax.grid(alpha=0.3)
            if j == 0:
                ax.set_ylabel(label(m), fontsize=8)
            if i == len(shown) - 1:
                ax.set_xlabel(f"{p} [{units.get(p, '1')}]"
                              + (" (condition)" if p in conditions else ""))
            if i == 0 and j == 0 and len(uniq) < len(xs):
                ax.legend(fontsize=7, loc="best")
    fig.suptitle("power and comfort against each swept parameter", fontsize=10)
    fig.tight_layout()
    paths["parameters"] = out_dir / "parameters.png"
    fig.savefig(paths["parameters"], dpi=110)
    plt.close(fig)

    _, text = best_designs(out_dir)
    paths["best"] = out_dir / "best.md"
    paths["best"].write_text(text + "\n", encoding="utf-8")
    paths["table"] = text
    return paths
