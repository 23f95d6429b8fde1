"""Comparison of impact results with the reference set in data/ (a regression check of the physics)."""
import json
import math

#: the inputs that define a reference run (the rest of a line is its outputs)
REFERENCE_INPUTS = ("velocity", "cells", "seed", "diameter", "density", "young", "Cn", "Ct", "Gfn", "Gft", "law", "failure",
                    "interface_points", "mu", "mu_plane", "en", "et", "dt", "theta", "tol", "max_sweeps", "warm_start", "warm_start_order",
                    "sweep_order", "domains", "relaxation", "anderson", "check_every", "rigid_after", "rigid_wake_speed", "rigid_intact",
                    "points_per_interface", "quiet", "window", "max_time", "shape")
#: outputs compared, relative tolerance for reals; integers must match exactly
COMPARED = ("W_k_plus", "W_f", "W_fracture_stored", "W_friction", "W_collision", "D_w", "eta", "e_k2", "N_failed", "N_f",
            "steps", "sweeps_total", "largest_fragment_fraction", "max_penetration", "rigid_cells")


def load_reference(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def inputs_of(run):
    """The inputs of a reference run (those it records: older files may lack later knobs, which then
    take their defaults)."""
    return {k: run[k] for k in REFERENCE_INPUTS if k in run}


def mismatches(reference, result, rtol=1e-6):
    """The compared outputs that differ: [(key, reference value, new value)]."""
    out = []
    for key in COMPARED:
        a, b = reference[key], result[key]
        if isinstance(a, int) and isinstance(b, int):
            same = a == b
        else:
            same = math.isclose(a, b, rel_tol=rtol, abs_tol=1e-300) or (abs(a) < 1e-30 and abs(b) < 1e-30)
        if not same:
            out.append((key, a, b))
    return out
