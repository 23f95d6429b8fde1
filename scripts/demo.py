"""Demo (the main job until the impact driver lands): a 100-cell bonded icosahedron hits a rigid plane
at 6 m/s; a short run reports the fracture, the solver's effort and the energy budget.

    scripts/yade-bcm -n -x scripts/demo.py [--cells N] [--seed S] [--velocity V] [--steps K] [--dt DT]
"""
import argparse
import sys
import time

from yade import O

import bcm

parser = argparse.ArgumentParser(prog="demo.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--cells", type=int, default=100, help="number of Voronoi cells (default 100)")
parser.add_argument("--seed", type=int, default=0, help="tessellation and orientation seed (default 0)")
parser.add_argument("--velocity", type=float, default=6.0, help="impact speed [m/s] (default 6)")
parser.add_argument("--steps", type=int, default=40, help="steps to run from first contact (default 40)")
parser.add_argument("--dt", type=float, default=2e-7, help="time step = collision duration [s] (default 2e-7)")
parser.add_argument("--vtk", metavar="DIR", help="write ParaView snapshots every 10 steps into DIR (open DIR/run.pvd)")
args = parser.parse_args(sys.argv[1:])
bcm.checks.positive("--velocity", args.velocity)
bcm.checks.positive("--dt", args.dt)
bcm.checks.integer("--steps", args.steps, 1)

t0 = time.perf_counter()
p = bcm.build_particle(n_cells=args.cells, seed=args.seed, orientation="random")
# lowest vertex half a step above the plane, falling at the impact speed
bcm.scene.place_above_plane(p, gap=0.5 * args.velocity * args.dt, velocity=(0, 0, -args.velocity))
bcm.scene.add_plane(0.0, mu=0.4)
O.engines = bcm.scene.engines(tolerance=1e-4, max_sweeps=1000)
O.dt = args.dt
O.trackEnergy = True
KE0 = bcm.scene.kinetic_energy()
print(p)
print("  interfaces %d (%.2f per cell), s^T = %.6g m^2, built in %.2f s" % (len(p.interfaces), p.mean_neighbours, p.total_interface_area, time.perf_counter() - t0))
solver = O.engines[-1]
fragments = bcm.Fragments(p)
vtk = bcm.VTKWriter(p, args.vtk, fragments) if args.vtk else None
if vtk:
    vtk.write()
t1 = time.perf_counter()
for k in range(args.steps):
    O.step()
    if vtk and ((k + 1) % 10 == 0 or k + 1 == args.steps):
        vtk.write()
    if (k + 1) % 10 == 0 or k + 1 == args.steps:
        sys.stderr.write("  step %4d/%d: %3d interfaces failed, %4d sweeps, %.1f s\n" % (k + 1, args.steps, solver.nFailed, solver.sweeps, time.perf_counter() - t1))
budget = bcm.scene.energy_budget(KE0)
print("after %d steps (%.3g s simulated, %.1f s wall):" % (args.steps, args.steps * args.dt, time.perf_counter() - t1))
print("  failed interfaces     %d of %d, damage D_w = s/s^T = %.4f" % (solver.nFailed, len(p.interfaces), solver.failedArea / p.total_interface_area))
print("  fragments             N_f = %d, largest %.1f %% of the mass" % (fragments.update(), 100 * fragments.largest_fraction()))
print("  fracture energy       %.6g J stored in the interfaces when they failed; paper's W_f = s G_f = %.6g J" % (budget["fracture"], solver.paperFractureEnergy))
print("  NLGS                  %.0f sweeps/step on %d points, %d steps unconverged (tolerance %g)" % (solver.totalSweeps / args.steps, solver.nPoints, solver.unconvergedSteps, solver.tolerance))
print("  energy [J]            initial kinetic %.6g" % KE0)
for name in bcm.scene.ENERGY_TERMS:
    print("    %-20s %+.6g" % (name, budget[name]))
print("  closure error         %.2e (relative)" % budget["closure_error"])
