"""Report of an identification: ``report.json``, ``report.html`` with PNG plots, ``.ssv``.

``report.json`` schema::

    {"variant": ...,
     "noise": {"displacement_std", "force_std", "voltage_std", "current_std",
               "force_nrmse_floor", "voltage_nrmse_floor"},
     "default_fmu": {"parameters": {...}, "inputs": {...}, "metrics": {...},
                     "residual": ["where the force residual sits", ...]},
     "baseline": {"parameters": {...}, "inputs": {...}, "metrics": {...},
                  "screening": {...}},
     "findings": [{"effect", "score", "evidence", "parameters", "metrics",
                   "gain": {"force": r, "voltage": q}}, ...],
     "verdict": effect or "none",
     "extended": {"effects": [...], "parameters": {...}, "inputs": {...}, "metrics": {...},
                  "screening": {...}, "rejected_by_core": [...]},
     "gain": {"force_nrmse_reduction": r, "voltage_nrmse_reduction": q}}

``parameters`` and ``inputs`` are FMU parameters and input start values that
differ from the FMU's defaults (what the ``.ssv`` holds); ``metrics`` are
held-out NRMSEs of the FMU's core with them (``default_fmu``: all samples),
``null`` for an absent signal. ``screening`` and the findings' parameters are
those of the fast screening fit that ranks the effects. Findings are ranked
best first; ``none`` marks the point below which no effect pays. A reduction
is ``1 - NRMSE_extended / NRMSE_baseline``.
"""

import contextlib
import html
import json
import os
from dataclasses import dataclass

import numpy as np

from shockfmu.identify.fit import measured, train_masks
from shockfmu.identify.models import SAMPLED
from shockfmu.identify.rank import concentration, describe_concentration
from shockfmu.identify.ssv import write_ssv
from shockfmu.outputs import replaced_atomically


def _clean(d):
    return {k: (float(v) if isinstance(v, (int, float, np.floating)) else v)
            for k, v in d.items()}


@dataclass
class Report:
    """Everything an identification found; see the module docstring for the JSON."""

    variant: str
    records: list
    ctx: object
    base_eval: object
    base_full: object
    ranked: list
    effects: list
    ext_eval: object
    ext_full: object
    calib: dict = None

    @property
    def warnings(self):
        """Plausibility warnings of the data (each names its file and column)."""
        return [w for r in self.records for w in r.warnings]

    @property
    def verdict(self):
        """Top-ranked effect, ``"none"`` when no effect pays (also in the FMU's core)."""
        if not self.effects:
            return "none"
        return self.ranked[0].effect if self.ranked else "none"

    @property
    def gain(self):
        """Held-out NRMSE reductions of the extended model vs the baseline (FMU cores)."""
        out = {}
        m0, m1 = self.calib["baseline"]["metrics"], self.calib["extended"]["metrics"]
        for key, gk in (("force_nrmse", "force_nrmse_reduction"),
                        ("voltage_nrmse", "voltage_nrmse_reduction")):
            b, e = m0.get(key), m1.get(key)
            out[gk] = (1.0 - e / b) if (b and e is not None) else None
        return out

    def fmu_parameters(self, which="extended"):
        """Parameters and inputs of a calibrated model that differ from the FMU defaults.

        They include :data:`~shockfmu.identify.models.SAMPLED`: identify drove
        the core with the data as samples.

        Parameters
        ----------
        which : str
            ``"default"``, ``"baseline"`` or ``"extended"``.

        Returns
        -------
        params, inputs : dict
            FMU parameters and input start values.
        """
        from shockfmu.identify.calibrate import changed

        c = self.calib[which]
        return changed(self.variant, dict(c["params"], **SAMPLED), c["inputs"])

    def to_dict(self):
        """The content of ``report.json``.

        Returns
        -------
        dict
            See the module docstring.
        """
        c = self.calib
        bp, bi = self.fmu_parameters("baseline")
        ep, ei = self.fmu_parameters("extended")
        dp, di = self.fmu_parameters("default")
        conc = concentration(self.records, _by_channel(c["default"]["preds"], self.records),
                             self.ctx)
        residual = [describe_concentration(conc, ch) for ch in conc]
        lag = phase_lag(self.records, c["default"]["preds"], self.ctx.f_dom)
        if lag is not None:
            residual.append(f"the force lags the data by {1e3 * lag:.1f} ms" if lag >= 0
                            else f"the force leads the data by {-1e3 * lag:.1f} ms")
        return {
            "variant": self.variant,
            "noise": dict(c["noise"]),
            "default_fmu": {"parameters": dp, "inputs": di, "metrics": c["default"]["metrics"],
                            "residual": residual},
            "baseline": {"parameters": bp, "inputs": bi,
                         "metrics": dict(c["baseline"]["metrics"]),
                         "screening": _clean(self.base_full.parameters)},
            "findings": [{"effect": c_.effect, "score": float(c_.score),
                          "evidence": c_.evidence, "parameters": _clean(c_.parameters),
                          "metrics": dict(c_.metrics),
                          "gain": _gains(self.base_eval.metrics, c_.metrics)}
                         for c_ in self.ranked],
            "verdict": self.verdict,
            "extended": {"effects": list(self.effects), "parameters": ep, "inputs": ei,
                         "rejected_by_core": list(c.get("rejected", [])),
                         "metrics": dict(c["extended"]["metrics"]),
                         "screening": _clean(self.ext_full.parameters)},
            "gain": self.gain,
        }

    def summary(self):
        """A short verdict for the terminal.

        Returns
        -------
        str
            The lines of the summary.
        """
        lines = []
        c = self.calib
        m0, m1, md = (c["baseline"]["metrics"], c["extended"]["metrics"],
                      c["default"]["metrics"])
        nz = c["noise"]
        for key, label in (("force_nrmse", "force"), ("voltage_nrmse", "voltage")):
            if md.get(key) is not None:
                lines.append(f"default FMU {label} NRMSE: {md[key]:.4f} "
                             f"(noise floor {nz[label + '_nrmse_floor']:.4f})")
        conc = concentration(self.records, _by_channel(c["default"]["preds"], self.records),
                             self.ctx)
        if "F" in conc:
            lines.append(f"default FMU: {describe_concentration(conc, 'F')}")
        top = self.ranked[0]
        if self.calib.get("rejected"):
            lines.append(f"{self.variant}: the baseline is enough; {top.effect} pays in the "
                         "screening fit but not in the FMU's core (verdict: none)")
        elif top.effect == "none" or not self.effects:
            lines.append(f"{self.variant}: the baseline is enough; no effect pays "
                         "for its parameters on held-out data (verdict: none)")
        else:
            lines.append(f"{self.variant}: the baseline misses {top.effect} "
                         f"(score {top.score:.3f})")
            lines.append(f"extended model: baseline + {' + '.join(self.effects)}")
        for key, label in (("force_nrmse", "force"), ("voltage_nrmse", "voltage")):
            if m0.get(key) is not None:
                lines.append(f"held-out {label} NRMSE: baseline {m0[key]:.4f}, "
                             f"extended {m1[key]:.4f} "
                             f"(reduction {100 * (1 - m1[key] / m0[key]):.1f} %)")
        return "\n".join(lines)

    # ---- output -------------------------------------------------------------
    def write(self, out):
        """Write ``report.json``, ``report.html`` (+ PNGs) and ``<variant>.ssv`` into ``out``.

        Parameters
        ----------
        out : str
            Output folder (created if needed).
        """
        os.makedirs(out, exist_ok=True)
        # Every file under a temporary name first; all are renamed together once all are
        # complete, so an interrupted write leaves the previous report whole, and the
        # report and the .ssv in the folder come from the same fit.
        with contextlib.ExitStack() as stack:
            def place(name):
                return stack.enter_context(replaced_atomically(os.path.join(out, name)))

            with open(place("report.json"), "w") as fh:
                json.dump(self.to_dict(), fh, indent=1)
            params, inputs = self.fmu_parameters("extended")
            params.update(inputs)
            write_ssv(place(f"{self.variant}.ssv"), params, self.variant,
                      name=f"identified {self.variant}: baseline"
                      + "".join(f" + {e}" for e in self.effects))
            plots = self._plots(place)
            self._html(place, plots)

    def _series(self):
        """Held-out-style predictions (training fit, all samples) of baseline and extended."""
        c = self.calib
        return (_by_channel(c["baseline"]["preds"], self.records),
                _by_channel(c["extended"]["preds"], self.records))

    def _plots(self, place):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        pb, pe = self._series()
        files = []
        chans = [ch for ch in ("F", "V") if ch in pb]
        units = {"F": ("force", "N"), "V": ("voltage", "V")}
        for i, r in enumerate(self.records[:4]):
            for ch in chans:
                y = measured(r, ch)
                label, unit = units[ch]
                fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
                cs = r.cycle_starts
                lo = cs[max(0, len(cs) - 4)]
                sl = slice(lo, len(r))
                ax[0, 0].plot(r.t[sl], y[sl], "k", lw=1.0, label="measured")
                ax[0, 0].plot(r.t[sl], pb[ch][i][sl], "C0", lw=1.0, label="baseline")
                ax[0, 0].plot(r.t[sl], pe[ch][i][sl], "C3--", lw=1.0, label="extended")
                m = train_masks(self.records)[i] if len(self.records) == 1 else None
                if m is not None and (~m).any() and r.t[np.argmax(~m)] >= r.t[lo]:
                    ax[0, 0].axvline(r.t[np.argmax(~m)], color="0.5", ls=":",
                                     label="held-out from here")
                elif m is not None:
                    ax[0, 0].set_title("(held-out part)", loc="right", fontsize=8)
                ax[0, 0].set_xlabel("time [s]")
                ax[0, 0].set_ylabel(f"{label} [{unit}]")
                ax[0, 0].legend(fontsize=8)
                ax[0, 0].set_title(f"{r.name}: {label} in time (last cycles)")
                xs = r.xs * 1e3
                if ch == "F":
                    ax[0, 1].plot(xs, y, "k", lw=0.6, label="measured")
                    ax[0, 1].plot(xs, pb[ch][i], "C0", lw=0.8, label="baseline")
                    ax[0, 1].plot(xs, pe[ch][i], "C3--", lw=0.8, label="extended")
                    ax[0, 1].set_xlabel("displacement [mm]")
                    ax[0, 1].set_title("damping loop")
                else:
                    ax[0, 1].plot(r.t, y - pe[ch][i], "C3", lw=0.6)
                    ax[0, 1].set_xlabel("time [s]")
                    ax[0, 1].set_title("extended residual in time")
                ax[0, 1].set_ylabel(f"{label} [{unit}]")
                ax[1, 0].plot(r.v, y, "k.", ms=1.5, label="measured")
                ax[1, 0].plot(r.v, pb[ch][i], "C0.", ms=1.0, label="baseline")
                ax[1, 0].plot(r.v, pe[ch][i], "C3.", ms=1.0, label="extended")
                ax[1, 0].set_xlabel("velocity [m/s]")
                ax[1, 0].set_ylabel(f"{label} [{unit}]")
                ax[1, 0].set_title(f"{label} vs velocity")
                ax[1, 1].plot(r.v, y - pb[ch][i], "C0.", ms=1.0, label="baseline")
                ax[1, 1].plot(r.v, y - pe[ch][i], "C3.", ms=1.0, label="extended")
                ax[1, 1].set_xlabel("velocity [m/s]")
                ax[1, 1].set_ylabel(f"residual [{unit}]")
                ax[1, 1].set_title("residual (measured - model) vs velocity")
                ax[1, 1].legend(fontsize=8)
                fig.tight_layout()
                fn = f"plot_{i}_{label}.png"
                fig.savefig(place(fn), dpi=90, format="png")
                plt.close(fig)
                files.append((r.name, label, fn))
        return files

    def _html(self, place, plots):
        d = self.to_dict()
        e = html.escape
        conc = concentration(self.records, self._series()[0], self.ctx)
        rows = "".join(
            f"<tr><td>{i + 1}</td><td>{e(f['effect'])}</td><td>{f['score']:.4f}</td>"
            f"<td>{e(f['evidence'])}</td><td>{e(_fmt_params(f['parameters']))}</td></tr>"
            for i, f in enumerate(d["findings"]))
        met = "".join(
            f"<tr><td>{k}</td><td>{_f(d['default_fmu']['metrics'].get(k))}</td>"
            f"<td>{_f(d['baseline']['metrics'].get(k))}</td>"
            f"<td>{_f(d['extended']['metrics'].get(k))}</td>"
            f"<td>{_f(d['noise'].get(k.split('_')[0] + '_nrmse_floor'))}</td></tr>"
            for k in ("force_nrmse", "voltage_nrmse"))
        where = "".join(f"<li>{e(describe_concentration(conc, ch))}</li>" for ch in conc)
        imgs = "".join(f"<h3>{e(n)}: {e(l)}</h3><img src='{e(f)}' alt='{e(l)} of {e(n)}'>"
                       for n, l, f in plots)
        um = ("<p>FMU parameters and inputs of the extended model (the <code>.ssv</code>): "
              + e(_fmt_params({**d['extended']['parameters'], **d['extended']['inputs']}))
              + "</p>")
        page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>shockfmu identify: {e(self.variant)}</title>
<style>body{{font-family:sans-serif;max-width:1150px;margin:auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:3px 6px;
vertical-align:top;font-size:90%}}</style></head><body>
<h1>Identification of a {e(self.variant)} absorber</h1>
<p>Files: {e(', '.join(r.name for r in self.records))}.</p>
<pre>{e(self.summary())}</pre>
<h2>Held-out metrics (NRMSE = RMS error / RMS signal)</h2>
<table><tr><th>metric</th><th>default FMU (all samples)</th><th>baseline</th><th>extended</th>
<th>noise floor</th></tr>{met}</table>
<h2>Where the baseline residual concentrates</h2><ul>{where}</ul>
<h2>Candidates, ranked</h2>
<table><tr><th>#</th><th>effect</th><th>score</th><th>evidence</th><th>parameters</th></tr>
{rows}</table>
<h2>Extended model</h2>
<p>Effects: {e(', '.join(self.effects) or 'none')}</p>
<p>Parameters: {e(_fmt_params(d['extended']['parameters']))}</p>{um}
<h2>Plots</h2>{imgs}
</body></html>
"""
        place("report.html").write_text(page)


def phase_lag(records, preds, f_dom):
    """Time by which predicted force lags the measured one.

    Cross-correlation peak within a quarter period, parabolic refinement.

    Parameters
    ----------
    records : list of Record
        The data (the first record is used).
    preds : list of dict
        Core predictions per record.
    f_dom : float
        Dominant motion frequency [Hz].

    Returns
    -------
    float or None
        Lag [s] (negative: a lead), ``None`` without force.
    """
    if records[0].force is None:
        return None
    r, p = records[0], preds[0]["F"]
    dt = float(np.median(np.diff(r.t)))
    y = r.force - r.force.mean()
    q = p - p.mean()
    kmax = max(1, int(0.25 / max(f_dom, 1e-9) / dt))
    kmax = min(kmax, len(y) // 4)
    lags = np.arange(-kmax, kmax + 1)
    cc = np.array([float(np.dot(q[max(0, k):len(q) + min(0, k)],
                                y[max(0, -k):len(y) - max(0, k)])) for k in lags])
    j = int(np.argmax(cc))
    frac = 0.0
    if 0 < j < len(cc) - 1:
        den = cc[j - 1] - 2 * cc[j] + cc[j + 1]
        frac = 0.5 * (cc[j - 1] - cc[j + 1]) / den if den != 0 else 0.0
    return float((lags[j] + frac) * dt)


def _gains(m0, m1):
    """Held-out NRMSE reduction per channel, ``{"force": r, "voltage": q}`` (``None`` if absent)."""
    out = {}
    for key, label in (("force_nrmse", "force"), ("voltage_nrmse", "voltage")):
        b, e = m0.get(key), m1.get(key)
        out[label] = (1.0 - e / b) if (b and e is not None) else None
    return out


def _by_channel(preds, records):
    """Per-record core predictions as ``{channel: [array per record]}`` (measured channels)."""
    out = {}
    for ch in ("F", "V"):
        if measured(records[0], ch) is not None:
            out[ch] = [p[ch] for p in preds]
    return out


def _f(x):
    return "-" if x is None else f"{x:.4f}"


def _fmt_params(p):
    return ", ".join(f"{k} = {v:.4g}" for k, v in p.items())
