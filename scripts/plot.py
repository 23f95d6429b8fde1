#!/usr/bin/python3
"""The paper's figures (MODEL.md §6) from a results file of scripts/sweep.py (or impact.py JSONs).

    scripts/plot.py RESULTS.jsonl [more results files or impact JSONs] [--out DIR] [--budget RUN.json]

Runs are grouped by their inputs (all but the seed): each point is the mean ± standard deviation over
seeds. A figure uses the runs whose other inputs are at the sweep's base values (the most frequent
value of each input); figures without at least two distinct x values are skipped, with a note.
Each PNG comes with the CSV of its numbers; fitted ω* (with standard errors) go to fits.csv.
Needs numpy and matplotlib, not YADE.
"""
import argparse
import collections
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402

from bcmpost import figures  # noqa: E402
from bcmpost.fits import damage_form, efficiency_form, fit_omega_star  # noqa: E402
from bcmpost.quantities import SURFACE_CONVENTIONS, in_surface_convention  # noqa: E402

#: inputs that define a condition (psi = Ct/Cn; window and max_time follow from v by default)
INPUTS = ("velocity", "cells", "diameter", "density", "young", "Cn", "psi", "Gfn", "Gft", "mu", "mu_plane", "en", "et",
          "dt", "tol", "max_sweeps", "points_per_interface", "quiet", "shape")
LABELS = {"velocity": "impact speed v [m/s]", "cells": "number of cells", "omega": "normalised impact energy ω",
          "Cn": "normal strength C_n [Pa]", "normalised_stress": "C_n s^T δt / (m v)", "mu": "friction between cells μ",
          "D_w": "damage D_w", "eta": "efficiency η", "e_k2": "e_k²", "chi": "χ = W_k⁺/W_f", "N_f": "number of fragments N_f"}

#: name, x, ys, curve (None: one curve), inputs allowed to vary, log x
FIGURES = (
    ("Nf_vs_cells", "cells", ("N_f",), None, {"cells"}, False),
    ("Dw_eta_vs_velocity", "velocity", ("D_w", "eta"), "Gfn", {"velocity", "Gfn", "Gft"}, False),
    ("Dw_eta_vs_omega", "omega", ("D_w", "eta"), None, {"velocity", "Gfn", "Gft"}, True),
    ("ek2_chi_vs_omega", "omega", ("e_k2", "chi"), None, {"velocity", "Gfn", "Gft"}, True),
    ("Dw_vs_Cn", "Cn", ("D_w",), None, {"Cn"}, True),
    ("Dw_vs_normalised_stress", "normalised_stress", ("D_w",), None, {"Cn", "velocity", "dt"}, True),
    ("Dw_vs_omega_by_psi", "omega", ("D_w",), "psi", {"velocity", "psi"}, True),
    ("Dw_vs_mu", "mu", ("D_w",), None, {"mu"}, False),
)


def load(paths, surface="interfaces"):
    """The runs of results files, with their surface-dependent quantities in the `surface` convention
    (bcmpost.quantities.SURFACE_CONVENTIONS)."""
    runs = []
    for path in paths:
        with open(path) as f:
            text = f.read()
        lines = [text] if text.lstrip().startswith("{") and text.count("\n") <= 1 else text.splitlines()
        for n, line in enumerate(lines, 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except ValueError:
                sys.stderr.write("plot: ignoring line %d of %s (not JSON)\n" % (n, path))
                continue
            r["psi"] = r["Ct"] / r["Cn"] if r.get("Cn") else None
            runs.append(in_surface_convention(r, surface) if "W_k_minus" in r else r)
    return runs


def base_values(runs):
    """The most frequent value of each input."""
    return {k: collections.Counter(json.dumps(r.get(k)) for r in runs).most_common(1)[0][0] for k in INPUTS}


def conditions(runs, varies, base):
    """Runs at the base values except for the inputs in `varies`, grouped by their inputs."""
    groups = collections.OrderedDict()
    for r in runs:
        if any(json.dumps(r.get(k)) != base[k] for k in INPUTS if k not in varies):
            continue
        groups.setdefault(tuple(json.dumps(r.get(k)) for k in INPUTS), []).append(r)
    return list(groups.values())


def stats(values):
    v = np.array([np.nan if x is None else x for x in values], float)
    v = v[np.isfinite(v)]
    return (float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, len(v)) if len(v) else (math.nan, math.nan, 0)


def make_figure(spec, runs, base, out):
    """One figure of FIGURES (PNG per quantity, and its CSV) into `out`: {"name", "rows" (the CSV's),
    "fitted" (ω* fits), "pngs"}, or the reason it was skipped (a string)."""
    name, x, ys, curve, varies, logx = spec
    groups = conditions(runs, varies, base)
    if len({json.dumps(round(stats([r[x] for r in g])[0], 12)) for g in groups}) < 2:
        return "skipped %s: fewer than two values of %s at the base point" % (name, x)
    rows = []
    for g in groups:
        x_mean, x_std, _ = stats([r[x] for r in g])
        row = {"curve": g[0].get(curve) if curve else "", "x_mean": x_mean, "x_std": x_std}
        for y in ys:
            row[y + "_mean"], row[y + "_std"], row["n"] = stats([r.get(y) for r in g])
        rows.append(row)
    rows.sort(key=lambda r: (str(r["curve"]), r["x_mean"]))
    with open(os.path.join(out, name + ".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    fitted, pngs = [], []
    for y in ys:
        series = []
        for c in sorted({str(r["curve"]) for r in rows}):
            sel = [r for r in rows if str(r["curve"]) == c]
            label = ("%s = %s" % (curve, c)) if curve else y
            series.append((label, [r["x_mean"] for r in sel], [r[y + "_mean"] for r in sel], [r[y + "_std"] for r in sel]))
        fits = []
        if x == "omega" and y in ("D_w", "eta") and not curve:
            form = damage_form if y == "D_w" else efficiency_form
            members = [r for g in groups for r in g]
            w, err = fit_omega_star([r["omega"] for r in members], [r[y] for r in members], form)
            if w is not None:
                grid = np.geomspace(min(r["omega"] for r in members) / 2, max(r["omega"] for r in members) * 2, 200)
                fits.append(("fit: ω* = %.3g ± %.2g" % (w, err), grid, form(grid, w)))
                fitted.append({"figure": name, "quantity": y, "omega_star": w, "standard_error": err, "runs": len(members)})
        png = "%s_%s.png" % (name, y) if len(ys) > 1 else name + ".png"
        figures.errorbar_figure(os.path.join(out, png), series, LABELS.get(x, x), LABELS.get(y, y),
                                title=name.replace("_", " "), logx=logx, fits=fits)
        pngs.append(png)
    return {"name": name, "rows": rows, "fitted": fitted, "pngs": pngs}


def make_figures(runs, out, say=lambda text: None):
    """Every figure of FIGURES from `runs` into `out`, and fits.csv: {figure name: make_figure's dict or
    the reason it was skipped}. `say` gets one line per figure and fit."""
    base = base_values(runs)
    made, fitted = {}, []
    for spec in FIGURES:
        made[spec[0]] = r = make_figure(spec, runs, base, out)
        if isinstance(r, str):
            say("plot: " + r)
        else:
            fitted += r["fitted"]
            say("plot: %s (%s)" % (spec[0], out))
    if fitted:
        with open(os.path.join(out, "fits.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(fitted[0].keys()))
            w.writeheader()
            w.writerows(fitted)
        for fit in fitted:
            say("plot: %s(ω) fit: ω* = %.4g ± %.2g (%d runs)" % (fit["quantity"], fit["omega_star"], fit["standard_error"], fit["runs"]))
    return made


def main(argv):
    parser = argparse.ArgumentParser(prog="plot.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+", help="results files (JSON lines from sweep.py, or impact.py JSONs)")
    parser.add_argument("--out", help="folder for the PNG and CSV files (default: RESULTS without extension + _figures)")
    parser.add_argument("--budget", metavar="RUN.json", help="an impact.py JSON with history (--history K): energy budget over time")
    parser.add_argument("--surface", default="interfaces", choices=SURFACE_CONVENTIONS,
                        help="how s and s^T count a failed interface: once ('interfaces', default) or from both cells "
                             "('faces': W_f, eta doubled, omega, chi halved; D_w, e_k2 unchanged)")
    args = parser.parse_args(argv)
    for p in args.results + ([args.budget] if args.budget else []):
        if not os.path.isfile(p):
            parser.error("%s: no such file" % p)
    out = args.out or os.path.splitext(args.results[0])[0] + "_figures"
    os.makedirs(out, exist_ok=True)
    runs = load(args.results, args.surface)
    if not runs:
        parser.error("no runs in %s" % ", ".join(args.results))
    make_figures(runs, out, say=print)
    budget_run = load([args.budget])[0] if args.budget else next((r for r in runs if r.get("history")), None)
    if budget_run:
        numbers = figures.energy_budget_plot(budget_run, os.path.join(out, "energy_budget.png"))
        with open(os.path.join(out, "energy_budget.csv"), "w", newline="") as f:
            w = csv.writer(f)
            keys = list(numbers.keys())
            w.writerow(keys)
            w.writerows(zip(*[numbers[k] for k in keys]))
        print("plot: energy_budget (%s)" % out)
    else:
        print("plot: skipped energy_budget: no run with history (give --budget RUN.json from impact.py --history 10)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
