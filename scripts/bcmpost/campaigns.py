"""Campaign files: named grids of impacts as data (TOML, or JSON), checked before anything runs.

    description = "what it is for"            # required
    seeds = "0-9"                             # default seeds, as --seeds (required)
    task_timeout = 3600                       # s, optional: a run still going then is killed (failed)
    [base]                                    # impact.py options of every run, optional
    cells = 100
    [[grid]]                                  # one or more grids; each list is an axis, the grid their product
    name = "velocity_Gf"                      # required, unique
    velocity = [1, 2, 4, 6]
    Gf = [0.5, 1, 2]
    extra = ["--max-sweeps", "500"]           # optional: impact.py options passed as written, unchecked

Option names are impact.py's without the dashes (`mu_plane` for --mu-plane); values are checked for type
and choice here, for range by impact.py when the run starts (a run refused there fails alone). A run is
identified by its options (base, then grid values) and its seed: a point shared by several grids runs once.
"""
import itertools
import json
import os

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

CAMPAIGNS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "data", "campaigns")

#: impact.py options a campaign may set: name -> float, int, bool or a tuple of the allowed strings
#: (tests/yade/test_campaign.py checks this table against `impact.py --help`: keep them in step)
OPTIONS = {
    "velocity": float, "cells": int, "diameter": float, "density": float, "young": float, "Cn": float, "Ct": float,
    "Gf": float, "Gfn": float, "Gft": float, "law": ("reversible", "plastic"), "failure": ("interface", "point"),
    "interface_points": ("ellipse", "vertices"), "psi": float, "mu": float, "mu_plane": float, "en": float, "et": float,
    "dt": float, "theta": float, "solver": ("newton", "nlgs"), "tol": float, "impact_tol": float, "impact_steps": int,
    "convergence": ("velocity", "impulse", "residual", "velocityOrResidual"), "max_iterations": int, "newton_rho": float, "newton_test_rho": float,
    "max_sweeps": int, "warm_start": bool, "warm_start_order": int,
    "sweep_order": ("forward", "alternating", "random"), "domains": int, "slabs_share": float, "threads": int, "relaxation": float, "anderson": int, "anderson_restart": float, "check_every": int, "compression_passes": int, "velocity_floor": float, "flight_tol": float, "newton_after": int, "delassus_every": int, "rigid_after": float, "rigid_wake_speed": float, "rigid_wake_restarts": bool, "rigid_intact": bool, "independent_parts": bool, "end_guard": bool, "guard_energy": float, "flight_end": bool, "flight_steps": int, "flight_sweeps": int,
    "points_per_interface": int, "quiet": float, "window": float, "max_time": float, "end_time": float,
    "shape": ("icosahedron", "sphere"), "landing": ("random", "vertex", "edge", "face"),
}
TOP_KEYS = ("description", "seeds", "task_timeout", "base", "grid")
GRID_KEYS = ("name", "extra")


class CampaignError(ValueError):
    """A campaign file that cannot be run: the message names the file and the key."""


def seeds_of(text):
    """'0-9' or '0,3,5' or '4' -> sorted list of seeds; ValueError naming the text otherwise."""
    out = []
    for part in str(text).split(","):
        a, _, b = part.strip().partition("-")
        try:
            lo, hi = int(a), int(b or a)
        except ValueError:
            raise ValueError("seeds %r: expected e.g. 0-9 or 0,3,5" % (text,))
        if lo < 0 or hi < lo:
            raise ValueError("seeds %r: seeds are integers >= 0, ranges lo-hi with lo <= hi" % (text,))
        out.extend(range(lo, hi + 1))
    return sorted(set(out))


def path_of(name):
    """A campaign name (data/campaigns/NAME.toml or .json) or a path to a campaign file."""
    if os.path.isfile(name):
        return name
    for ext in (".toml", ".json"):
        candidate = os.path.join(CAMPAIGNS, name + ext)
        if os.path.isfile(candidate):
            return candidate
    known = sorted(os.path.splitext(f)[0] for f in os.listdir(CAMPAIGNS)) if os.path.isdir(CAMPAIGNS) else []
    raise CampaignError("campaign %r: no such file, and not one of the named campaigns (%s) in %s"
                        % (name, ", ".join(known) or "none", CAMPAIGNS))


def _value(where, key, value):
    """One option value, checked for type (and choice); floats normalised so that 6 and 6.0 are one run."""
    kind = OPTIONS[key]
    if isinstance(kind, tuple):
        if value not in kind:
            raise CampaignError("%s: %s = %r is invalid: must be one of %s" % (where, key, value, ", ".join(kind)))
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise CampaignError("%s: %s = %r is invalid: must be true or false" % (where, key, value))
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind is int and not isinstance(value, int)):
        raise CampaignError("%s: %s = %r is invalid: must be %s" % (where, key, value, "an integer" if kind is int else "a number"))
    if value != value or value in (float("inf"), float("-inf")):
        raise CampaignError("%s: %s = %r is invalid: must be finite" % (where, key, value))
    return float(value) if kind is float else value


def _options(where, table, allowed_extra=()):
    if not isinstance(table, dict):
        raise CampaignError("%s: expected a table of impact options, got %r" % (where, table))
    axes = {}
    for key, value in table.items():
        if key in allowed_extra:
            continue
        if key not in OPTIONS:
            raise CampaignError("%s: unknown key %r (impact options: %s)" % (where, key, ", ".join(OPTIONS)))
        values = value if isinstance(value, list) else [value]
        if not values:
            raise CampaignError("%s: %s = [] is invalid: give at least one value" % (where, key))
        axes[key] = [_value(where, key, v) for v in values]
    return axes


def load(name):
    """The campaign NAME (or file): {"name", "path", "description", "seeds", "task_timeout", "grids"},
    each grid {"name", "axes": {option: [values]}, "extra": [...]} with the base merged in.
    Raises CampaignError naming the file and the key on anything it would not run."""
    path = path_of(name)
    try:
        if path.endswith(".json"):
            with open(path) as f:
                data = json.load(f)
        else:
            if tomllib is None:
                raise CampaignError("%s: reading TOML needs Python 3.11 (tomllib); give a .json campaign" % path)
            with open(path, "rb") as f:
                data = tomllib.load(f)
    except (ValueError, OSError) as e:  # tomllib.TOMLDecodeError and json.JSONDecodeError are ValueErrors
        raise CampaignError("%s: cannot read it: %s" % (path, e))
    if not isinstance(data, dict):
        raise CampaignError("%s: expected a table at the top" % path)
    for key in data:
        if key not in TOP_KEYS:
            raise CampaignError("%s: unknown key %r (known: %s)" % (path, key, ", ".join(TOP_KEYS)))
    for key in ("description", "seeds", "grid"):
        if key not in data:
            raise CampaignError("%s: missing key %r" % (path, key))
    if not isinstance(data["description"], str):
        raise CampaignError("%s: description must be a string" % path)
    try:
        seeds = seeds_of(data["seeds"]) if isinstance(data["seeds"], (str, int)) and not isinstance(data["seeds"], bool) else None
    except ValueError as e:
        raise CampaignError("%s: %s" % (path, e))
    if seeds is None:
        raise CampaignError("%s: seeds = %r is invalid: expected e.g. \"0-9\"" % (path, data["seeds"]))
    timeout = data.get("task_timeout")
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0):
        raise CampaignError("%s: task_timeout = %r is invalid: must be a number of seconds > 0" % (path, timeout))
    base = _options("%s [base]" % path, data.get("base", {}))
    if any(len(v) != 1 for v in base.values()):
        raise CampaignError("%s [base]: options take one value each (lists belong in a [[grid]])" % path)
    grids, names = [], set()
    if not isinstance(data["grid"], list) or not data["grid"]:
        raise CampaignError("%s: grid must be one or more [[grid]] tables" % path)
    for n, table in enumerate(data["grid"], 1):
        where = "%s [[grid]] #%d" % (path, n)
        if not isinstance(table, dict):
            raise CampaignError("%s: expected a table" % where)
        gname = table.get("name")
        if not isinstance(gname, str) or not gname:
            raise CampaignError("%s: missing key 'name' (a non-empty string)" % where)
        if gname in names:
            raise CampaignError("%s: name = %r is used twice" % (where, gname))
        names.add(gname)
        where = "%s [[grid]] %r" % (path, gname)
        extra = table.get("extra", [])
        if not isinstance(extra, list) or not all(isinstance(x, str) for x in extra):
            raise CampaignError("%s: extra = %r is invalid: must be a list of strings (impact.py options)" % (where, extra))
        axes = dict(base)
        axes.update(_options(where, table, GRID_KEYS))
        grids.append({"name": gname, "axes": axes, "extra": list(extra)})
    return {"name": os.path.splitext(os.path.basename(path))[0], "path": path, "description": data["description"],
            "seeds": seeds, "task_timeout": timeout, "grids": grids}


def command_line(options, extra=()):
    """impact.py options of one run (seed included)."""
    out = []
    for key, value in sorted(options.items()):
        if key == "warm_start":
            out += [] if value else ["--no-warm-start"]
        elif isinstance(value, bool):  # the other switches take no value: --rigid-intact / --no-rigid-intact
            out += ["--" + ("" if value else "no-") + key.replace("_", "-")]
        elif key == "seed":
            out += ["--seed", str(value)]
        else:
            out += ["--" + key.replace("_", "-"), repr(value) if isinstance(value, float) else str(value)]
    return out + list(extra)


def run_key(options, extra=()):
    """Identity of a run in a results file: its options (seed included) and extra options."""
    return json.dumps({"options": options, "extra": list(extra)}, sort_keys=True)


def expand(campaign, seeds=None):
    """Every run of the campaign once, seed by seed: (run_key, options, grid names, impact.py options).
    A run shared by several grids lists all of them."""
    runs = {}
    for grid in campaign["grids"]:
        keys = list(grid["axes"])
        for values in itertools.product(*(grid["axes"][k] for k in keys)):
            for seed in campaign["seeds"] if seeds is None else seeds:
                options = dict(zip(keys, values), seed=seed)
                key = run_key(options, grid["extra"])
                if key in runs:
                    runs[key][2].append(grid["name"])
                else:
                    runs[key] = (key, options, [grid["name"]], command_line(options, grid["extra"]))
    # seed by seed: a campaign stopped half-way has whole sets of conditions, not whole conditions
    return sorted(runs.values(), key=lambda r: r[1]["seed"])
