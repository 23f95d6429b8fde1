"""One-parameter fits of the paper's forms in the normalised impact energy ω (MODEL.md §6):

    D_w(ω) = (ω/ω*)² / (1 + (ω/ω*)²)        η(ω) = (1/ω*) (ω/ω*) / (1 + (ω/ω*)²)  (= D_w/ω)
"""
import math

import numpy as np


def damage_form(omega, w):
    x = (np.asarray(omega, float) / w) ** 2
    return x / (1 + x)


def efficiency_form(omega, w):
    x = np.asarray(omega, float) / w
    return (x / w) / (1 + x * x)


def fit_omega_star(omega, y, form):
    """Least-squares ω* of `form` through the points (omega, y); returns (ω*, standard error), the error
    from the residual variance and the sensitivity of the form to ω* (linearised), None with < 2 points."""
    omega, y = np.asarray(omega, float), np.asarray(y, float)
    ok = np.isfinite(omega) & np.isfinite(y) & (omega > 0)
    omega, y = omega[ok], y[ok]
    if len(omega) < 2:
        return None, None

    def rss(logw):
        return float(np.sum((form(omega, math.exp(logw)) - y) ** 2))

    # golden-section search on log ω* over a wide bracket, after a coarse scan (the RSS can be multimodal)
    grid = np.linspace(math.log(omega.min()) - 5, math.log(omega.max()) + 5, 201)
    k = int(np.argmin([rss(g) for g in grid]))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    for _ in range(100):
        c, d = b - g * (b - a), a + g * (b - a)
        if rss(c) < rss(d):
            b = d
        else:
            a = c
    w = math.exp(0.5 * (a + b))
    h = 1e-6 * w
    slope = (form(omega, w + h) - form(omega, w - h)) / (2 * h)
    dof = max(len(omega) - 1, 1)
    denom = float(np.sum(slope ** 2))
    err = math.sqrt(rss(math.log(w)) / dof / denom) if denom > 0 else float("inf")
    return w, err
