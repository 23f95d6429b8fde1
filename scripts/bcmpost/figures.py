"""Figures of impact results (matplotlib, Agg backend: no display needed).

Every figure function writes a PNG and returns the numbers it plotted, so that callers can save them
as CSV next to the picture.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: the terms of an impact's energy budget, bottom to top in the stacked plot, with their labels
BUDGET_TERMS = (("kinetic", "kinetic"), ("interfaceStored", "stored in intact interfaces"),
                ("plastic", "plastic flow of intact interfaces"), ("fracture", "fracture"),
                ("collisionCells", "collisions between cells"), ("collisionPlane", "collisions with the plane"),
                ("frictionCells", "friction between cells"), ("frictionPlane", "friction on the plane"),
                ("inertiaRotation", "inertia rotation (numerical)"))


def energy_budget_plot(result, path):
    """Stacked energy terms of one impact over time (needs result["history"]); their sum is the energy
    put in, W_k⁻ + the work of gravity, drawn as a line: the gap between them is the closure error."""
    h = result.get("history")
    if not h or not h.get("t"):
        raise ValueError("energy_budget_plot: the result has no history (run the impact with --history K or --plot)")
    t = 1e6 * np.array(h["t"])
    layers = [np.array(h.get(k, [0.0] * len(h["t"]))) for k, _ in BUDGET_TERMS]
    supplied = result["W_k_minus"] - np.array(h["gravWork"])
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.stackplot(t, [1e6 * y for y in layers], labels=[label for _, label in BUDGET_TERMS], alpha=0.85)
    ax.plot(t, 1e6 * supplied, "k--", lw=1, label="W_k⁻ + work of gravity")
    ax.set_xlabel("time after contact [µs]")
    ax.set_ylabel("energy [µJ]")
    ax.set_title("Energy budget: v = %g m/s, %d cells, seed %d; D_w = %.3f, N_f = %d"
                 % (result["velocity"], result["N_cells"], result["seed"], result["D_w"], result["N_f"]), fontsize=9)
    ax.set_xlim(t[0], t[-1])
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return {"t_us": t.tolist(), **{k: list(y) for (k, _), y in zip(BUDGET_TERMS, layers)}, "supplied": supplied.tolist()}


def errorbar_figure(path, series, xlabel, ylabel, title="", logx=False, fits=()):
    """One panel of mean ± std curves. series: [(label, x, mean, std)]; fits: [(label, x, y)] as lines."""
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for label, x, m, s in series:
        ax.errorbar(x, m, yerr=s, marker="o", ms=4, capsize=3, lw=1, label=label)
    for label, x, y in fits:
        ax.plot(x, y, "--", lw=1, label=label)
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    if len(series) + len(fits) > 1:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
