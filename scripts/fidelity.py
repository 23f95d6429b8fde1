#!/usr/bin/python3
"""What moves the paper's headline result (ω* = 1.81, peak η ≈ 0.27): a controlled study of the model's
unknowns and of LMGC90-style variants, in two stages.

    scripts/fidelity.py [--stage screening|confirmation] [--out data/fidelity] [--seeds 1-3] [--jobs 2]
                        [--only NAME ...] [--report-only]

screening     G_f = 1, v = 4, 5.5, 7.5, 10 m/s, numerics within a few % of tight ones on D_w (tol 1e-3,
              <= 1000 sweeps), each run stopped at max(60 µs, 360 µs / v) after contact (interfaces have
              stopped failing by then); for every combination of the law's reading (reversible, plastic),
              the failure's granularity (interface, point) and the points' placement (ellipse, vertices),
              and, one at a time from the default: δt x0.1, x0.3, x3; W_k⁺ at the quiet end instead of the
              fixed instant; NLGS stopping as LMGC90 does (tol 1e-4 checked every 50 sweeps); θ = 1;
              μ_plane = 0; μ between cells 0.2 (the low end of the paper's range) and 0.
confirmation  the default physics with default numerics (tol 1e-4, <= 3000 sweeps), G_f = 0.5, 1, 2 at
              matched ω (v ∝ √G_f), 5 seeds, stopped at the same instant as the screening's runs (D_w and η
              are final there; e_k² is that instant's, see the screening's "quiet end" variant): the
              collapse across G_f.

Runs go to OUT/<stage>.jsonl as they finish, seed after seed (so that an interrupted study has every
variant at the first seeds): the same command resumes. OUT/<stage>.md gets one table per surface
convention (fitted ω* ± standard error from D_w(ω) and from η(ω), peak η, e_k² and χ, the spread of D_w
between seeds), the energy split at the velocity nearest ω*, and OUT/<stage>_*.png the D_w(ω) and η(ω)
points with the fits and the paper's curve.
"""
import argparse
import collections
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402

from bcmpost import campaigns, fits, results, runner  # noqa: E402
from bcmpost.figures import plt  # noqa: E402
from bcmpost.quantities import SURFACE_CONVENTIONS, collision_duration, in_surface_convention  # noqa: E402

PAPER_OMEGA_STAR = 1.81
SCREENING_VELOCITIES = (4.0, 5.5, 7.5, 10.0)
SCREENING_NUMERICS = ["--tol", "1e-3", "--max-sweeps", "1000"]
DEFAULT_DT = collision_duration(1e-3, 2500.0, 70e9)  # the default particle's (impact.py's default dt)
#: the factorial variants: (name, impact.py options); the first is the default physics
FACTORIAL = [("%s/%s/%s" % (law, failure, points), ["--law", law, "--failure", failure, "--interface-points", points])
             for law in ("reversible", "plastic") for failure in ("interface", "point") for points in ("ellipse", "vertices")]
#: one at a time from the default physics (cheapest first: a seed's block then fills in that order)
ONE_AT_A_TIME = [
    ("mu_plane=0", ["--mu-plane", "0"]),
    ("mu=0.2", ["--mu", "0.2"]),
    ("mu=0", ["--mu", "0"]),
    ("theta=1", ["--theta", "1"]),
    ("dt x3", ["--dt", repr(3 * DEFAULT_DT)]),
    ("lmgc90 stopping", ["--tol", "1e-4", "--check-every", "50", "--max-sweeps", "3000"]),
    ("dt x0.3", ["--dt", repr(0.3 * DEFAULT_DT)]),
    ("quiet end", ["--quiet", "1e-3"]),
    ("dt x0.1", ["--dt", repr(0.1 * DEFAULT_DT)]),
]
CONFIRMATION_GF = (0.5, 1.0, 2.0)
CONFIRMATION_VELOCITIES = (4.0, 6.0, 8.0, 10.0)  # at G_f = 1; × √G_f for the others (same ω)
#: energy terms of the split, as fractions of W_k⁻
SPLIT = (("W_f", "fracture (W_f)"), ("W_fracture_stored", "fracture, as booked"), ("W_plastic", "plastic (intact)"),
         ("W_stored", "stored (intact)"), ("W_friction_plane", "friction, plane"), ("W_friction_cells", "friction, cells"),
         ("W_collision_plane", "collisions, plane"), ("W_collision_cells", "collisions, cells"), ("W_k_plus", "W_k⁺"))


def end_time(velocity):
    return max(60e-6, 360e-6 / velocity)


def screening_plan(seeds):
    """[(tag, options)]: tag = (variant, velocity, seed); seed-major, the factorial first in each seed."""
    plan = []
    for seed in seeds:
        for name, extra in FACTORIAL + ONE_AT_A_TIME:
            for v in SCREENING_VELOCITIES:
                options = ["--velocity", repr(v), "--seed", str(seed), "--Gf", "1"] + SCREENING_NUMERICS
                if name != "quiet end":
                    options += ["--end-time", repr(end_time(v))]
                # the later options win in argparse: a variant's numerics replace the screening's
                plan.append(((name, v, seed), options + extra))
    return plan


def confirmation_plan(seeds):
    plan = []
    for seed in seeds:
        for Gf in CONFIRMATION_GF:
            for v1 in CONFIRMATION_VELOCITIES:
                v = round(v1 * math.sqrt(Gf), 4)
                plan.append((("default, G_f=%g" % Gf, v, seed), ["--velocity", repr(v), "--seed", str(seed), "--Gf", repr(Gf),
                                                                 "--end-time", repr(end_time(v))]))
    return plan


def tag_of(run):
    return (run["fidelity_variant"], run["velocity"], run["seed"])


def _fmt(x, err=None, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    text = "%.*g" % (digits, x)
    return text + (" ± %.2g" % err if err is not None and math.isfinite(err) else "")


def summarise(runs, surface):
    """Per variant: fitted ω* (D_w and η forms), peak η, means, seed spread; runs in that convention."""
    by_variant = collections.OrderedDict()
    for r in runs:
        by_variant.setdefault(r["fidelity_variant"], []).append(in_surface_convention(r, surface))
    rows = []
    for name, rs in by_variant.items():
        omega = [r["omega"] for r in rs]
        w_d, e_d = fits.fit_omega_star(omega, [r["D_w"] for r in rs], fits.damage_form)
        w_e, e_e = fits.fit_omega_star(omega, [r["eta"] for r in rs], fits.efficiency_form)
        per_v = collections.defaultdict(list)
        for r in rs:
            per_v[r["velocity"]].append(r)
        spread = max((float(np.std([r["D_w"] for r in g], ddof=1)) for g in per_v.values() if len(g) > 1), default=None)
        rows.append({
            "variant": name, "runs": len(rs), "seeds": len({r["seed"] for r in rs}),
            "omega_star_D": w_d, "omega_star_D_err": e_d, "omega_star_eta": w_e, "omega_star_eta_err": e_e,
            "peak_eta_fit": 1 / (2 * w_e) if w_e else None, "max_eta": max(r["eta"] for r in rs),
            "e_k2": float(np.mean([r["e_k2"] for r in rs])), "chi": float(np.mean([r["chi"] for r in rs if r["chi"] is not None] or [np.nan])),
            "D_w_seed_spread": spread, "per_velocity": per_v, "wall_s": float(np.mean([r["wall_time_s"] for r in rs])),
        })
    return rows


def paired_with(reference, runs, surface):
    """Each variant against `reference` on the same (velocity, seed) pairs, which cancels the seeds'
    scatter: [(variant, pairs, ω* of the variant, ω* of the reference on the same pairs, mean D_w ratio,
    mean e_k² ratio)]."""
    base = {(r["velocity"], r["seed"]): in_surface_convention(r, surface) for r in runs if r["fidelity_variant"] == reference}
    by_variant = collections.OrderedDict()
    for r in runs:
        if r["fidelity_variant"] != reference and (r["velocity"], r["seed"]) in base:
            by_variant.setdefault(r["fidelity_variant"], []).append(in_surface_convention(r, surface))
    out = []
    for name, rs in by_variant.items():
        refs = [base[(r["velocity"], r["seed"])] for r in rs]
        w, _ = fits.fit_omega_star([r["omega"] for r in rs], [r["D_w"] for r in rs], fits.damage_form)
        w0, _ = fits.fit_omega_star([r["omega"] for r in refs], [r["D_w"] for r in refs], fits.damage_form)
        ratio = [r["D_w"] / b["D_w"] for r, b in zip(rs, refs) if b["D_w"] > 0]
        ek = [r["e_k2"] / b["e_k2"] for r, b in zip(rs, refs) if b["e_k2"] > 0]
        out.append((name, len(rs), w, w0, float(np.mean(ratio)) if ratio else None, float(np.mean(ek)) if ek else None))
    return out


def paired_lines(reference, runs):
    """The report's table of each variant paired with `reference` (see paired_with)."""
    lines = ["## Each variant against %s on the same velocities and seeds (interfaces)" % reference, "",
              "Seeds scatter D_w far more than most variants move it; pairing each run with the reference run of "
              "the same velocity and seed cancels that scatter.", "",
              "| variant | pairs | ω* (D_w fit) | ω* of the reference, same pairs | ratio | mean D_w / reference | mean e_k² / reference |",
              "|---|---|---|---|---|---|---|"]
    for name, n, w, w0, d, e in paired_with(reference, runs, "interfaces"):
        lines.append("| %s | %d | %s | %s | %s | %s | %s |" % (name, n, _fmt(w), _fmt(w0), _fmt(w / w0 if w and w0 else None),
                                                            _fmt(d), _fmt(e)))
    lines.append("")
    return lines


def energy_split(row):
    """Mean fractions of W_k⁻ at the velocity whose mean ω is nearest the variant's ω* (a row of
    summarise in the interface convention)."""
    per_v = row["per_velocity"]
    target = row["omega_star_D"] or PAPER_OMEGA_STAR
    v = min(per_v, key=lambda v: abs(math.log(np.mean([r["omega"] for r in per_v[v]]) / target)))
    return v, {k: float(np.mean([r[k] / r["W_k_minus"] for r in per_v[v]])) for k, _ in SPLIT}


def collapse_across_fracture_energies(runs):
    """[(mean ω, [D_w spread of each seed])] over the ω levels reached with more than one G_f.  Runs of
    one seed share ω when v/√G_f is the same (the particle, so its mass and s^T, is the seed's)."""
    groups = collections.defaultdict(dict)
    for r in runs:
        groups[(r["seed"], round(r["velocity"] / math.sqrt(r["Gfn"]), 2))][r["Gfn"]] = r
    levels = collections.defaultdict(list)
    for (_, level), by_gf in groups.items():
        if len(by_gf) > 1:
            D = [r["D_w"] for r in by_gf.values()]
            levels[level].append((float(np.mean([r["omega"] for r in by_gf.values()])), max(D) - min(D)))
    # one level per v/√G_f, over the seeds (their ω differ a little: each seed's particle is its own)
    return [(float(np.mean([o for o, _ in g])), [d for _, d in g]) for _, g in sorted(levels.items())]


def figure(path, rows, key, form, title, surface):
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    xs = np.geomspace(0.3, 40, 200)
    for row in rows:
        pts = [(r["omega"], r[key]) for g in row["per_velocity"].values() for r in g]
        line = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=3, alpha=0.7, label=row["variant"])[0]
        w = row["omega_star_D" if key == "D_w" else "omega_star_eta"]
        if w:
            ax.plot(xs, form(xs, w), "-", lw=0.8, color=line.get_color())
    ax.plot(xs, form(xs, PAPER_OMEGA_STAR), "k--", lw=1.5, label="paper, ω* = 1.81 (its own convention)")
    ax.set_xscale("log")
    ax.set_xlabel("ω = W_k⁻ / W_f^T (%s)" % surface)
    ax.set_ylabel(key)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(out, stage, runs, expected):
    lines = ["# Fidelity study: %s" % stage, "",
             "Written by `scripts/fidelity.py --stage %s` from %d of its %d runs (%s.jsonl). ω* fitted by least "
             "squares on the paper's forms; the paper: ω* = 1.81, peak η = 1/(2ω*) ≈ 0.276." % (stage, len(runs), expected, stage), ""]
    rows_of = {surface: summarise(runs, surface) for surface in SURFACE_CONVENTIONS}
    for surface, rows in rows_of.items():
        lines += ["## Surface counted as %s" % surface, "",
                  "| variant | runs (seeds) | ω* from D_w | ω* from η | peak η (fit) | max η | mean e_k² | mean χ | D_w spread between seeds | wall s/run |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for row in rows:
            lines.append("| %s | %d (%d) | %s | %s | %s | %s | %s | %s | %s | %.0f |" % (
                row["variant"], row["runs"], row["seeds"], _fmt(row["omega_star_D"], row["omega_star_D_err"]),
                _fmt(row["omega_star_eta"], row["omega_star_eta_err"]), _fmt(row["peak_eta_fit"]), _fmt(row["max_eta"]),
                _fmt(row["e_k2"]), _fmt(row["chi"]), _fmt(row["D_w_seed_spread"], digits=2), row["wall_s"]))
        lines.append("")
        for key, form, title in (("D_w", fits.damage_form, "damage"), ("eta", fits.efficiency_form, "efficiency")):
            name = "%s_%s_%s.png" % (stage, key, surface)
            figure(os.path.join(out, name), rows, key, form, "%s against ω, %s" % (title, surface), surface)
            lines.append("![%s](%s)" % (name, name))
        lines.append("")
    reference = runs[0]["fidelity_variant"]
    if stage == "screening":  # the confirmation's variants differ in G_f: equal velocities are not equal ω
        lines += paired_lines(reference, runs)
    rows = rows_of["interfaces"]
    lines += ["## Where the impact energy goes (fractions of W_k⁻, at the velocity nearest ω*, interfaces)", "",
              "| variant | v [m/s] | " + " | ".join(label for _, label in SPLIT) + " |",
              "|---|---|" + "---|" * len(SPLIT)]
    for row in rows:
        v, split = energy_split(row)
        lines.append("| %s | %g | %s |" % (row["variant"], v, " | ".join("%.3f" % split[k] for k, _ in SPLIT)))
    lines += ["", "## Per velocity (interfaces): mean D_w, η, e_k² over the seeds", "",
              "| variant | " + " | ".join("v = %g" % v for v in sorted({r["velocity"] for r in runs})) + " |",
              "|---|" + "---|" * len({r["velocity"] for r in runs})]
    for row in rows:
        cells = []
        for v in sorted({r["velocity"] for r in runs}):
            g = row["per_velocity"].get(v, [])
            cells.append("%.3f / %.3f / %.3f" % (np.mean([r["D_w"] for r in g]), np.mean([r["eta"] for r in g]),
                                                 np.mean([r["e_k2"] for r in g])) if g else "–")
        lines.append("| %s | %s |" % (row["variant"], " | ".join(cells)))
    collapse = collapse_across_fracture_energies(runs)
    if collapse:
        lines += ["", "## Collapse across G_f: D_w at equal ω (same seed, v ∝ √G_f)", "",
                  "| mean ω (interfaces) | seeds | mean spread of D_w (max − min over G_f) | largest spread |", "|---|---|---|---|"]
        for omega, spreads in collapse:
            lines.append("| %.3g | %d | %.3f | %.3f |" % (omega, len(spreads), np.mean(spreads), max(spreads)))
    with open(os.path.join(out, stage + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def main(argv):
    parser = argparse.ArgumentParser(prog="fidelity.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--stage", default="screening", choices=("screening", "confirmation"))
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "fidelity"),
                        help="output folder (default: the repository's data/fidelity)")
    parser.add_argument("--seeds", type=campaigns.seeds_of, help="seeds (default: 1-3 for screening, 0-4 for confirmation)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel runs (default: the cores)")
    parser.add_argument("--only", nargs="+", metavar="VARIANT", help="run only these variants (names as in the report)")
    parser.add_argument("--report-only", action="store_true", help="write the report from the runs so far, run nothing")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs %d is invalid: must be >= 1" % args.jobs)
    seeds = args.seeds or ([1, 2, 3] if args.stage == "screening" else [0, 1, 2, 3, 4])
    plan = screening_plan(seeds) if args.stage == "screening" else confirmation_plan(seeds)
    known = {tag[0] for tag, _ in plan}
    for name in args.only or ():
        if name not in known:
            parser.error("--only %r is not a variant of the %s stage: %s" % (name, args.stage, ", ".join(sorted(known))))
    if args.only:
        plan = [(tag, o) for tag, o in plan if tag[0] in args.only]
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, args.stage + ".jsonl")
    results.drop_partial_line(path, "fidelity")
    runs = results.read_runs(path, tag_of, "fidelity")
    todo = [(tag, options) for tag, options in plan if tag not in runs]
    if not args.report_only and todo:
        progress = runner.Progress("fidelity", len(plan), len(plan) - len(todo))
        for tag, result in runner.parallel(todo, args.jobs):
            if isinstance(result, RuntimeError):
                progress.update(False)
                progress.note("fidelity: %s failed: %s" % (tag, str(result).splitlines()[0]))
                continue
            result.pop("history", None)
            result["fidelity_variant"] = tag[0]
            results.append_run(path, result)
            runs[tag] = result
            progress.update(True)
        progress.finish()
    done = [runs[tag] for tag, _ in plan if tag in runs]
    if done:
        write_report(args.out, args.stage, done, len(plan))
        print("fidelity: %d/%d runs; report in %s" % (len(done), len(plan), os.path.join(args.out, args.stage + ".md")))
    else:
        print("fidelity: no runs yet")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
