#!/usr/bin/python3
"""A named campaign of impacts from one command: runs its grids, then the paper's figures and a summary.

    scripts/campaign.py NAME --out DIR [--seeds 0-9] [--scheduler ADDRESS | --jobs N] [--task-timeout S]

NAME is a campaign of data/campaigns/ (paper, smoke) or the path of a campaign file (format:
bcmpost/campaigns.py, docs/campaigns.md). Runs go to DIR/runs.jsonl, one line per finished run, written
by this process only and synced; failed attempts (error and stderr tail) to DIR/failed.jsonl. A failed or
timed-out run is retried once. Interrupted, the same command resumes: runs already in DIR/runs.jsonl
are skipped, whatever backend ran them. Then DIR/figures/ (plot.py's figures and fits) and DIR/summary.md.

Backends: --jobs N local processes (default: one per core); --scheduler tcp://HOST:8786 a running Dask
scheduler; --scheduler local:N a Dask LocalCluster of N worker processes on this machine (loopback only).
Plain Python; every run is a `scripts/yade-bcm -n -x scripts/impact.py` process on the machine that runs it.
"""
import argparse
import math
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from bcmpost import campaigns, results, runner  # noqa: E402
from bcmpost.paths import cannot_write  # noqa: E402

WHO = "campaign"


def run_campaign(campaign, todo, out, backend, timeout, progress):
    """Runs `todo` (from campaigns.expand) on `backend`, appending each finished run to out/runs.jsonl and
    each failed attempt to out/failed.jsonl; returns the number of runs that failed twice."""
    path, failed_path = os.path.join(out, "runs.jsonl"), os.path.join(out, "failed.jsonl")
    by_key = {key: (options, grids) for key, options, grids, _ in todo}
    lost = 0
    for key, outcome, attempt, final in runner.run_tasks([(key, cmd) for key, _, _, cmd in todo], backend, timeout):
        options, grids = by_key[key]
        if outcome["ok"]:
            result = outcome["result"]
            result.pop("history", None)
            result.update(run_key=key, campaign=campaign["name"], grids=grids)
            results.append_run(path, result)  # the only writer: this thread
        else:
            results.append_run(failed_path, {"run_key": key, "options": options, "attempt": attempt,
                                             "retried": not final, "error": outcome["error"],
                                             "host": outcome.get("host"), "stderr_tail": outcome["stderr_tail"]})
            progress.note("%s: failed (attempt %d%s): %s" % (WHO, attempt, ", will retry" if not final else "", outcome["error"]))
            lost += final
        if final:
            progress.update(outcome["ok"])
    return lost


def _fmt(x, err=None):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return "%.3g ± %.2g" % (x, err) if err is not None and math.isfinite(err) else "%.3g" % x


def write_summary(campaign, out, plan, seeds, failures, backend_text):
    """Figures and fits by plot.py's functions into out/figures/, and the one-page out/summary.md, from
    the runs of `plan` (campaigns.expand) found in out/runs.jsonl."""
    import plot  # numpy and matplotlib: only now, so that a bad campaign is refused without them
    path = os.path.join(out, "runs.jsonl")
    runs = plot.load([path]) if os.path.exists(path) else []
    keys = {run[0] for run in plan}
    mine = [r for r in runs if r.get("run_key") in keys]
    lines = ["# Campaign `%s`" % campaign["name"], "", campaign["description"], "",
             "- campaign file: `%s`; seeds %s" % (campaign["path"], _seed_text(seeds)),
             "- runs: %d of %d in `runs.jsonl`; %d failed (attempts in `failed.jsonl`); last run on %s"
             % (len(mine), len(plan), failures, backend_text), ""]
    if not mine:
        lines += ["No finished runs yet: nothing to plot."]
    else:
        figdir = os.path.join(out, "figures")
        os.makedirs(figdir, exist_ok=True)
        made = plot.make_figures(mine, figdir)
        fits = [f for m in made.values() if isinstance(m, dict) for f in m["fitted"]]
        lines += ["## Fits of the paper's forms in ω (all runs of the D_w(ω), η(ω) figure)", ""]
        if fits:
            # the surface counted from both cells of each interface halves ω, so ω* too (docs/paper_comparison.md)
            lines += ["| quantity | ω* ± standard error | ω* with faces counted | runs |", "|---|---:|---:|---:|"]
            lines += ["| %s | %s | %s | %d |" % (f["quantity"], _fmt(f["omega_star"], f["standard_error"]),
                                               _fmt(0.5 * f["omega_star"], 0.5 * f["standard_error"]), f["runs"]) for f in fits]
        else:
            lines += ["No fit: fewer than two values of ω at the base point."]
        lines += ["", "## Peak efficiency η", ""] + _peak_eta(made.get("Dw_eta_vs_omega"), fits)
        lines += ["", "## Number of fragments against the number of cells", ""] + _plateau(made.get("Nf_vs_cells"))
        lines += ["", "## Figures (PNG with its CSV, in `figures/`)", ""]
        for name, m in made.items():
            if isinstance(m, dict):
                lines += ["- %s: %s" % (name, ", ".join("[%s](figures/%s)" % (p, p) for p in m["pngs"]))]
            else:
                lines += ["- %s" % m]
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def _seed_text(seeds):
    return "%d-%d" % (seeds[0], seeds[-1]) if seeds == list(range(seeds[0], seeds[-1] + 1)) else ",".join(map(str, seeds))


def _peak_eta(figure, fits):
    if not isinstance(figure, dict):
        return ["Not measured: %s." % (figure or "no η(ω) figure")]
    best = max(figure["rows"], key=lambda r: r["eta_mean"] if math.isfinite(r["eta_mean"]) else -1)
    text = ["Largest mean η over the conditions: %s at ω = %s (%d seeds)."
            % (_fmt(best["eta_mean"], best["eta_std"]), _fmt(best["x_mean"]), best["n"])]
    eta_fit = [f for f in fits if f["quantity"] == "eta"]
    if eta_fit:
        w = eta_fit[0]["omega_star"]
        text += ["The fitted form peaks at η = 1/(2ω*) = %s, at ω = ω* = %s (faces counted: η = %s at ω = %s; the paper: "
                 "0.276 at 1.81)." % (_fmt(0.5 / w), _fmt(w), _fmt(1 / w), _fmt(0.5 * w))]
    return text


def _plateau(figure):
    if not isinstance(figure, dict):
        return ["Not measured: %s." % (figure or "no N_f(N_cells) figure")]
    rows = sorted(figure["rows"], key=lambda r: r["x_mean"])
    text = ["| cells | N_f (mean ± std) | seeds |", "|---:|---:|---:|"]
    text += ["| %d | %s | %d |" % (round(r["x_mean"]), _fmt(r["N_f_mean"], r["N_f_std"]), r["n"]) for r in rows]
    a, b = rows[-2], rows[-1]
    change = (b["N_f_mean"] - a["N_f_mean"]) / a["N_f_mean"] if a["N_f_mean"] else float("nan")
    within = abs(b["N_f_mean"] - a["N_f_mean"]) <= math.hypot(a["N_f_std"], b["N_f_std"])
    text += ["", "From %d to %d cells N_f changes by %s %%: %s." % (round(a["x_mean"]), round(b["x_mean"]), _fmt(100 * change),
             "within the scatter over seeds (a plateau)" if within else "more than the scatter over seeds (no plateau yet)")]
    return text


def main(argv):
    parser = argparse.ArgumentParser(prog="campaign.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", help="campaign name (a file of data/campaigns/) or path of a campaign file")
    parser.add_argument("--out", required=True, help="output folder (runs.jsonl, failed.jsonl, figures/, summary.md)")
    parser.add_argument("--seeds", help="seeds, e.g. 0-9 or 0,3,5 (default: the campaign's)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="Dask: tcp://HOST:PORT of a running scheduler, or local:N for a LocalCluster of N workers")
    where.add_argument("--jobs", type=int, help="local processes at a time (default: the number of cores)")
    parser.add_argument("--task-timeout", type=float, help="seconds after which a run is killed and counted failed "
                        "(default: the campaign's task_timeout, else none)")
    parser.add_argument("--progress-every", type=int, default=10, help="when stderr is not a terminal, a progress line every N runs (default 10)")
    parser.add_argument("--dry-run", action="store_true", help="list the runs still to do and stop")
    parser.add_argument("--no-summary", action="store_true", help="run only: no figures, no summary.md")
    args = parser.parse_args(argv)
    try:
        campaign = campaigns.load(args.name)
        seeds = campaigns.seeds_of(args.seeds) if args.seeds is not None else None
    except ValueError as e:  # CampaignError included: nothing has run
        parser.error(str(e))
    if args.jobs is not None and args.jobs < 1:
        parser.error("--jobs %d is invalid: must be >= 1" % args.jobs)
    if args.task_timeout is not None and not args.task_timeout > 0:
        parser.error("--task-timeout %g is invalid: must be > 0 seconds" % args.task_timeout)
    if args.progress_every < 1:
        parser.error("--progress-every %d is invalid: must be >= 1" % args.progress_every)
    if args.scheduler and args.scheduler.startswith("local:"):
        try:
            runner.parse_local_workers(args.scheduler)
        except ValueError as e:
            parser.error(str(e))
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        parser.error("--out %s: cannot create the folder (%s)" % (args.out, e.strerror or e))
    for name in ("runs.jsonl", "failed.jsonl", "summary.md"):
        reason = cannot_write(os.path.join(args.out, name))
        if reason:
            parser.error("--out %s: cannot write %s there (%s)" % (args.out, name, reason))
    timeout = args.task_timeout or campaign["task_timeout"]

    path = os.path.join(args.out, "runs.jsonl")
    results.drop_partial_line(path, WHO)
    results.drop_partial_line(os.path.join(args.out, "failed.jsonl"), WHO)
    done = results.read_runs(path, lambda r: r["run_key"], WHO)
    plan = campaigns.expand(campaign, seeds)
    todo = [run for run in plan if run[0] not in done]
    sys.stderr.write("%s: %s: %d runs (%d grids × seeds %s), %d already in %s, %d to do\n"
                     % (WHO, campaign["name"], len(plan), len(campaign["grids"]), _seed_text(seeds or campaign["seeds"]),
                        len(plan) - len(todo), path, len(todo)))
    if args.dry_run:
        for key, _, grids, cmd in todo:
            print("%s: %s" % ("+".join(grids), " ".join(cmd)))
        return 0
    failures = 0
    backend_text = "nothing (all done before)"
    if todo:
        # a terminated client (kill, batch system) cleans up like an interrupted one
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
        try:
            backend = runner.backend_for(args.scheduler, args.jobs)
        except (RuntimeError, ValueError, OSError) as e:
            parser.error("--scheduler %s: %s" % (args.scheduler, e))
        backend_text = backend.description
        sys.stderr.write("%s: running on %s%s\n" % (WHO, backend_text, ", task timeout %g s" % timeout if timeout else ""))
        progress = runner.Progress(WHO, len(plan), done=len(plan) - len(todo), every=args.progress_every)
        try:
            failures = run_campaign(campaign, todo, args.out, backend, timeout, progress)
        except (KeyboardInterrupt, SystemExit):
            progress.finish()
            sys.stderr.write("%s: interrupted; finished runs are in %s, run the same command to resume\n" % (WHO, path))
            raise
        finally:
            backend.close()
        progress.finish()
    if not args.no_summary:
        write_summary(campaign, args.out, plan, seeds or campaign["seeds"], failures, backend_text)
        sys.stderr.write("%s: summary in %s\n" % (WHO, os.path.join(args.out, "summary.md")))
    if failures:
        sys.stderr.write("%s: %d runs failed twice (see %s); run the same command to try them again\n"
                         % (WHO, failures, os.path.join(args.out, "failed.jsonl")))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
