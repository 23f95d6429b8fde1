"""Comparison of impact results with the reference set in data/ (a regression check of the physics)."""
import json
import math

#: the inputs that define a reference run (the rest of a line is its outputs)
REFERENCE_INPUTS = ("velocity", "cells", "seed", "diameter", "density", "young", "Cn", "Ct", "Gfn", "Gft", "law", "failure",
                    "interface_points", "mu", "mu_plane", "en", "et", "dt", "theta", "tol", "impact_tol", "impact_steps", "max_sweeps", "warm_start", "warm_start_order",
                    "sweep_order", "domains", "relaxation", "anderson", "check_every", "rigid_after", "rigid_wake_speed", "rigid_wake_restarts", "rigid_intact", "end_guard", "guard_energy", "flight_end", "flight_steps", "flight_sweeps",
                    "points_per_interface", "quiet", "window", "max_time", "shape")
#: outputs compared, and how far they may move.  The impacts are chaotic at round-off level: the same build gives
#: the same bits on one machine, but on another CPU (an AMD EPYC against a Xeon; presumably the maths libraries'
#: code paths for it, not traced further) the run takes another path from the first differing bit on, as a solver
#: change within its tolerance does.  Measured on two
#: machines (2026-12-17): D_w, N_f identical or within 2 % and one fragment, e_k² and W_k⁺ within 1.3 %, steps
#: within 1 %, sweeps within -39 % .. +1.4 %.  The bands below are wider than that and far narrower than what a
#: change of the physics does (tests/yade/test_impact.py checks that one is caught).
#: key: (relative tolerance, absolute tolerance)
BANDS = {
    "W_k_plus": (0.1, 0), "W_f": (0.05, 0), "W_fracture_stored": (0.05, 0), "W_friction": (0.1, 0), "W_collision": (0.1, 0),
    "D_w": (0.05, 1e-3), "eta": (0.05, 1e-4), "e_k2": (0.1, 0), "N_failed": (0.05, 2), "N_f": (0, 2), "steps": (0.1, 0),
    "sweeps_total": (1.0, 0), "largest_fragment_fraction": (0.05, 0), "max_penetration": (0.1, 1e-9),
}
COMPARED = tuple(BANDS)


#: what makes two runs the same impact: its physics and their discretisation (solver knobs and end rules aside); a tight
#: reference (data/tight_impacts.jsonl) is the same impact solved far tighter
SAME_IMPACT = ("velocity", "cells", "seed", "diameter", "density", "young", "Cn", "Ct", "Gfn", "Gft", "law", "failure",
               "interface_points", "mu", "mu_plane", "en", "et", "dt", "theta", "points_per_interface", "shape", "landing")


def same_impact(a, b):
    return all(a.get(k) == b.get(k) for k in SAME_IMPACT)


def tight_references_of(run, references):
    """Every one of `references` that is the same impact as `run` (several tight runs of one impact, solved by
    different iterations, show how closely its outputs are determined at all)."""
    return [ref for ref in references if same_impact(ref, run)]


def tight_reference_of(run, references):
    """The first of `references` that is the same impact as `run`, or None."""
    return next(iter(tight_references_of(run, references)), None)


def percent_off(value, base):
    """value relative to base in percent (0 where base is 0)."""
    return 100 * (value / base - 1) if base else 0.0


def off_range(value, values, relative=True):
    """How far `value` lies outside the range of `values`: 0 inside it, else the distance to its nearer end, in
    percent of that end if `relative` (0 where that end is 0), else as a plain difference (signed: + above)."""
    low, high = min(values), max(values)
    if low <= value <= high:
        return 0.0
    end = high if value > high else low
    return percent_off(value, end) if relative else value - end


#: the accuracy criterion of issue 12 against tight runs: D_w and e_k² within these percentages, N_f within this count
CRITERION = {"D_w": 1.0, "e_k2": 3.0, "N_f": 1}


def meets_criterion(errors):
    """errors: {"D_w": %, "e_k2": %, "N_f": count} -> whether all are within CRITERION."""
    return all(abs(errors[k]) <= bound for k, bound in CRITERION.items())


def errors_against(run, tights):
    """A run's errors against its impact's tight runs: against the first one ("first") and against the range the
    tight runs span ("range": 0 inside it), each {"D_w": %, "e_k2": %, "N_f": count}."""
    first = tights[0]
    return {"first": {"D_w": percent_off(run["D_w"], first["D_w"]), "e_k2": percent_off(run["e_k2"], first["e_k2"]),
                      "N_f": run["N_f"] - first["N_f"]},
            "range": {"D_w": off_range(run["D_w"], [t["D_w"] for t in tights]),
                      "e_k2": off_range(run["e_k2"], [t["e_k2"] for t in tights]),
                      "N_f": off_range(run["N_f"], [t["N_f"] for t in tights], relative=False)}}


def load_reference(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def inputs_of(run):
    """The inputs of a reference run (those it records: older files may lack later knobs, which then
    take their defaults)."""
    return {k: run[k] for k in REFERENCE_INPUTS if k in run}


def mismatches(reference, result):
    """The compared outputs outside their bands: [(key, reference value, new value)]."""
    out = []
    for key, (rel, ab) in BANDS.items():
        a, b = reference[key], result[key]
        if a is None or b is None:
            same = a is b
        else:
            same = abs(b - a) <= max(rel * abs(a), ab)
        if not same:
            out.append((key, a, b))
    return out
