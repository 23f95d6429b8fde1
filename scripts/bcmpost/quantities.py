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
