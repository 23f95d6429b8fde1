"""Benchmark of the Moreau–Jean/NLGS solver: cost per contact-point update, sweeps per step, wall time
per step, for a bonded-cell particle resting on the plane and during an impact, warm start on and off.

    scripts/yade-bcm -n -x scripts/bench_solver.py [--cells 100 1000] [--steps 40] [--dt 2e-7] [--tol 1e-4]
                                                   [--rigid-intact off on] [--warm on off] [--cases rest impact]

--rigid-intact: off, every cell on its own (NLGS on all points); on (the solver's default), intact fragments solved
as checked rigid bodies (MoreauJeanSolver.rigidIntact): a resting particle is one body on the plane's points.
"""
import argparse
import sys
import time

from yade import O

import bcm

parser = argparse.ArgumentParser(prog="bench_solver.py")
parser.add_argument("--cells", type=int, nargs="+", default=[100, 1000])
parser.add_argument("--steps", type=int, default=40)
parser.add_argument("--dt", type=float, default=2e-7)
parser.add_argument("--tol", type=float, default=1e-4)
parser.add_argument("--max-sweeps", type=int, default=1000)
parser.add_argument("--velocity", type=float, default=6.0)
parser.add_argument("--cases", nargs="+", default=["rest", "impact"], choices=["rest", "impact"])
parser.add_argument("--warm", nargs="+", default=["on", "off"], choices=["on", "off"])
parser.add_argument("--rigid-intact", nargs="+", default=["off", "on"], choices=["on", "off"])
args = parser.parse_args(sys.argv[1:])


def setup(n, speed, warm, rigid):
    O.reset()
    p = bcm.build_particle(n_cells=n, seed=1, orientation="random")
    # resting: lowest vertex on the plane; impact: half a step above it, falling at `speed`
    bcm.scene.place_above_plane(p, gap=0.5 * speed * args.dt, velocity=(0, 0, -speed))
    bcm.scene.add_plane(0.0)
    O.engines = bcm.scene.engines(tolerance=args.tol, max_sweeps=args.max_sweeps, warmStart=warm, rigidIntact=rigid)
    O.dt = args.dt
    return p


print("%6s %8s %6s %6s %8s %10s %10s %12s %12s %10s %10s %8s %8s %12s %12s" % ("cells", "case", "warm", "rigid", "points", "sweeps/st", "max sw", "ns/update", "ms/step", "detect ms", "solve ms", "unconv", "refused", "first ms", "later ms/st"))
for n in args.cells:
    for case, speed in (("rest", 0.0), ("impact", args.velocity)):
        if case not in args.cases:
            continue
        for warm, rigid in ((w == "on", r == "on") for w in args.warm for r in args.rigid_intact):
            setup(n, speed, warm, rigid)
            O.timingEnabled = True
            s = O.engines[-1]
            loop = [e for e in O.engines if type(e).__name__ in ("InteractionLoop", "InsertionSortCollider")]
            sweeps, walls = [], []
            for _ in range(args.steps):
                t0 = time.perf_counter()
                O.step()
                walls.append(time.perf_counter() - t0)
                sweeps.append(s.sweeps)
            wall = sum(walls)
            # detection = collider + InteractionLoop (contact geometry); solve = MoreauJeanSolver
            print("%6d %8s %6s %6s %8d %10.1f %10d %12.1f %12.2f %10.2f %10.2f %8d %8d %12.2f %12.2f" % (
                n, case, "on" if warm else "off", "on" if rigid else "off", s.nPoints, sum(sweeps) / len(sweeps), max(sweeps),
                1e9 * s.solveTime / max(s.totalUpdates, 1), 1e3 * wall / args.steps,
                1e-6 * sum(e.execTime for e in loop) / args.steps, 1e-6 * s.execTime / args.steps, s.unconvergedSteps, s.rigidRefused,
                1e3 * walls[0], 1e3 * sum(walls[1:]) / max(len(walls) - 1, 1)))
            if rigid:
                print("       rigid checks %d, refused %d, inner factorisations %d" % (s.rigidChecks, s.rigidRefused, s.rigidFactorizations))
            sys.stdout.flush()
