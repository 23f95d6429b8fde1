"""The impact's output quantities from its energies and areas (MODEL.md §5, the paper's eqs. 12-25).

All energies in J, areas in m². Ratios whose denominator vanishes are None (JSON null), not inf/NaN.
"""
import math


def collision_duration(diameter, density, young):
    """The time an elastic wave needs to cross the particle, D sqrt(ρ/E) [s]: how long a real collision
    takes to load the whole particle, used as the default time step (MODEL.md §3)."""
    return diameter * math.sqrt(density / young)


def _ratio(a, b):
    return a / b if b > 0 else None


def impact_quantities(W_k_minus, W_k_plus, W_f, s_total, s_failed, G_f):
    """The paper's quantities of one impact.

    W_k_minus  kinetic energy at impact, m v²/2
    W_k_plus   kinetic energy of all fragments once the impact is over
    W_f        fracture energy Σ s_i G_f,i over the failed interfaces (eq. 12)
    s_total    total interface area s^T; s_failed: failed area s
    G_f        fracture energy per unit area defining W_f^T = s^T G_f
    """
    W_f_total = s_total * G_f
    return {
        "W_f_total": W_f_total,
        "D_w": _ratio(s_failed, s_total),          # damage, eq. 13 (= W_f / W_f^T for one G_f)
        "eta": _ratio(W_f, W_k_minus),             # fragmentation efficiency, eq. 14
        "omega": _ratio(W_k_minus, W_f_total),     # normalised impact energy, eq. 15
        "e_k2": _ratio(W_k_plus, W_k_minus),       # effective restitution squared, eq. 22
        "chi": _ratio(W_k_plus, W_f),              # eq. 23
        "W_c": W_k_minus - W_k_plus - W_f,         # collisions and friction, eq. 25
    }


def normalised_stress(Cn, s_total, dt, mass, velocity):
    """C_n s^T δt / (m v): the tensile impulse all interfaces can carry in one step (the collision
    duration) against the particle's momentum."""
    return Cn * s_total * dt / (mass * velocity)


#: Largest ℓ/d_c accepted silently.  ℓ = G_f/C is the largest relative displacement an interface takes
#: before it fails, d_c = (V/N)^(1/3) the mean cell size.  The model keeps the cells rigid and the intact
#: interfaces on their initial planes, and a failed interface becomes a contact whose gap is the opening:
#: all of that needs ℓ << d_c.  The paper's parameters give ℓ/d_c <= 0.015 (1 µm against ~140 µm at
#: C = 1 MPa, G_f <= 2 J/m², 100 cells), so 0.1 flags runs an order of magnitude outside its range.
VALIDITY_RATIO = 0.1


def validity(Cn, Ct, Gfn, Gft, volume, n_cells):
    """The model's validity check (MODEL.md §2): ℓ_n = G_fn/C_n, ℓ_t = G_ft/C_t [m], the mean cell size
    d_c [m], the larger ratio ℓ/d_c, and whether it exceeds VALIDITY_RATIO.  A zero strength with a
    non-zero fracture energy gives ℓ = ∞ (None in JSON): such an interface opens freely and never fails."""
    def length(G, C):
        if C > 0:
            return G / C
        return 0.0 if G == 0 else None
    d_c = (volume / n_cells) ** (1.0 / 3.0)
    ell_n, ell_t = length(Gfn, Cn), length(Gft, Ct)
    ratio = None if ell_n is None or ell_t is None else max(ell_n, ell_t) / d_c
    return {"ell_n": ell_n, "ell_t": ell_t, "cell_size": d_c, "ell_over_cell_size": ratio,
            "validity_warning": ratio is None or ratio > VALIDITY_RATIO}


#: How the created surface s and the total interface area s^T are counted.  'interfaces' (the JSON's
#: main keys): a failed interface of area a adds a, s^T = Σ interface areas.  'faces': each interface is
#: counted from both of its cells, a failed one adds the 2a of cohesionless faces it creates; the
#: paper's wording ("the total cohesionless surface area created") can be read that way.  D_w and e_k²
#: do not depend on it; W_f, W_f^T and η double, ω and χ halve.
SURFACE_CONVENTIONS = ("interfaces", "faces")


def in_surface_convention(run, surface):
    """A copy of an impact's result with its surface-dependent quantities in the given convention (the
    result itself holds the 'interfaces' one)."""
    if surface not in SURFACE_CONVENTIONS:
        raise ValueError("surface = %r is invalid: must be one of %s" % (surface, ", ".join(SURFACE_CONVENTIONS)))
    out = dict(run)
    if surface == "faces":
        for key in ("W_f", "W_f_total", "s_total", "s_failed"):
            if out.get(key) is not None:
                out[key] = 2 * out[key]
        out.update(impact_quantities(run["W_k_minus"], run["W_k_plus"], out["W_f"], out["s_total"], out["s_failed"],
                                     run["Gfn"]))
    out["surface"] = surface
    return out


def failure_difference(run, reference):
    """The interfaces that failed in one of two runs of the same particle and not in the other, from their
    "failed_interfaces": (indices failed only in `run`, indices failed only in `reference`), sorted. At the damage
    of the default impact one interface is ~1–5 % of D_w: a D_w difference of a few percent is often one interface."""
    mine = {k for k, _, _ in run["failed_interfaces"]}
    theirs = {k for k, _, _ in reference["failed_interfaces"]}
    return sorted(mine - theirs), sorted(theirs - mine)
