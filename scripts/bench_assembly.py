"""Assemblies: N particles side by side in one scene, each an impact on the plane (100 cells, 6 m/s, seeds 0..N-1 unless
told otherwise), run for a fixed number of steps with the impact's default numerics, each configuration after the
other in one process; and each particle alone where it lies in the row (the same coordinates, so that with independent
parts it moves exactly as in the assembly), for the sum their separate runs cost.  Prints one line per run and a
table: wall time, sweeps per step (the step's longest solve), point updates, unconverged steps, failed interfaces,
and the ratio of the assembly's wall time to its particles' separate runs.

    scripts/yade-bcm -n -x scripts/bench_assembly.py --particles 1 2 4 --steps 300 --configs parts whole
"""
import argparse
import sys
import time

import bcm
from bcm import scene
from bcm.impact import ImpactSettings, engines_for, landing_orientation, materials_for
from yade import O

CONFIGS = {
    "parts": ({}, "the defaults: independent parts solved one after the other (MoreauJeanSolver.independentParts)"),
    "parts2": ({"threads": 2, "domains": 1}, "the defaults, the independent parts solved side by side on 2 threads, one domain (the same bits as on 1)"),
    "slabs2": ({"threads": 2}, "the defaults on 2 threads as impact.py takes them (yade -j2): 4 domains, a step in slabs only where one part holds 3/4 of its points"),
    "slabsalways2": ({"threads": 2, "slabs_share": 0.0}, "4 domains on 2 threads, every step in slabs across the whole assembly (the rule before 2026-12-25, evening)"),
    "whole": ({"independent_parts": False}, "each step's problem solved as one (the rule until 2026-12-25)"),
}

parser = argparse.ArgumentParser(prog="bench_assembly.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--particles", type=int, nargs="+", default=[1, 2, 4], help="assembly sizes (default 1 2 4)")
parser.add_argument("--steps", type=int, default=300, help="steps of each run (default 300: 57 us, the fracture)")
parser.add_argument("--configs", nargs="+", default=["parts", "whole"], choices=sorted(CONFIGS),
                    help="; ".join("%s = %s" % (k, v[1]) for k, v in sorted(CONFIGS.items())))
parser.add_argument("--velocity", type=float, default=6.0, help="impact velocity of every particle [m/s] (default 6)")
parser.add_argument("--cells", type=int, default=100, help="cells per particle (default 100)")
parser.add_argument("--spacing", type=float, default=3.0, help="distance between the particles' centres, in diameters (default 3)")
args = parser.parse_args(sys.argv[1:])
if args.steps < 1 or min(args.particles) < 1 or args.spacing <= 1:
    parser.error("--steps and --particles must be >= 1, --spacing > 1 (particles that do not overlap)")


def run(seeds, overrides, first_slot=0):
    """The particles of these seeds side by side (the first in slot first_slot of the row), run for args.steps steps:
    the solver's counters and the wall time."""
    O.reset()
    base = ImpactSettings(velocity=args.velocity, cells=args.cells, **overrides).checked()
    material, plane_material = materials_for(base)
    for k, seed in enumerate(seeds):
        s = ImpactSettings(velocity=args.velocity, cells=args.cells, seed=seed).checked()
        p = bcm.build_particle(n_cells=s.cells, diameter=s.diameter, shape=s.shape, seed=seed, material=material,
                               orientation=landing_orientation(s), center=(args.spacing * s.diameter * (first_slot + k), 0, 0))
        scene.place_above_plane(p, gap=0.0, velocity=(0, 0, -s.velocity))
    scene.add_plane(0.0, material=plane_material)
    O.engines = engines_for(base)
    O.dt = base.dt
    solver = O.engines[-1]
    t0 = time.perf_counter()
    largest = 0
    for _ in range(args.steps):
        O.step()
        largest = max(largest, solver.nParts)
    wall = time.perf_counter() - t0
    nlgs_updates = solver.totalUpdates - solver.newtonUpdates
    return {"wall": wall, "sweeps": solver.totalSweeps, "updates": solver.totalUpdates, "unconverged": solver.unconvergedSteps,
            "failed": solver.nFailed, "parts": largest, "solver": solver.solveTime,
            "ns": 1e9 * (solver.solveTime - solver.newtonTime) / nlgs_updates if nlgs_updates else 0.0}


rows = []
alone = {}
for n in args.particles:
    seeds = list(range(n))
    for name in args.configs:
        overrides = CONFIGS[name][0]
        for seed in seeds:  # each particle alone where it lies in the row (the same coordinates), once per configuration
            if (name, seed) not in alone:
                alone[(name, seed)] = run([seed], overrides, first_slot=seed)
                r = alone[(name, seed)]
                print("alone  %-6s seed %d: %.2f s (solver %.2f s, %.0f ns per NLGS update), %d sweeps, %d unconverged, %d failed"
                      % (name, seed, r["wall"], r["solver"], r["ns"], r["sweeps"], r["unconverged"], r["failed"]), flush=True)
        r = alone[(name, 0)] if n == 1 else run(seeds, overrides)
        separate = sum(alone[(name, seed)]["wall"] for seed in seeds)
        rows.append((n, name, r, separate))
        print("N = %d  %-6s: %.2f s (separate runs %.2f s; solver %.2f s, %.0f ns per NLGS update), %d sweeps, %d updates, %d unconverged, %d failed, up to %d parts"
              % (n, name, r["wall"], separate, r["solver"], r["ns"], r["sweeps"], r["updates"], r["unconverged"], r["failed"], r["parts"]), flush=True)

print("\n| particles | configuration | wall | / separate runs | solver | ns per NLGS update | sweeps per step | point updates | unconverged | failed | parts |")
print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for n, name, r, separate in rows:
    print("| %d | %s | %.2f s | %.2f | %.2f s | %.0f | %.1f | %.3g | %d | %d | %d |"
          % (n, name, r["wall"], r["wall"] / separate, r["solver"], r["ns"], r["sweeps"] / args.steps, r["updates"], r["unconverged"], r["failed"], r["parts"]))
