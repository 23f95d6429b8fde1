"""Demo (the main job until the impact driver lands): build the default bonded-cell particle and
report it.   scripts/yade-bcm -n -x scripts/demo.py [--cells N] [--seed S]"""
import argparse
import sys
import time

from yade import O

import bcm

parser = argparse.ArgumentParser(prog="demo.py", description=__doc__)
parser.add_argument("--cells", type=int, default=100, help="number of Voronoi cells (default 100)")
parser.add_argument("--seed", type=int, default=0, help="tessellation seed (default 0)")
args = parser.parse_args(sys.argv[1:])

t0 = time.perf_counter()
p = bcm.build_particle(n_cells=args.cells, seed=args.seed, orientation="random")
dt = time.perf_counter() - t0
print(p)
print("  cells                 %d (Polyhedra bodies %d..%d)" % (p.n_cells, p.cell_ids[0], p.cell_ids[-1]))
print("  interfaces            %d (%.2f per cell), total area s^T = %.6g m^2" % (len(p.interfaces), p.mean_neighbours, p.total_interface_area))
print("  volume                %.9g m^3, mass %.6g kg, diameter %g m" % (p.volume, p.mass, p.diameter))
print("  tiny faces dropped    %d" % p.stats["tiny_faces_dropped"])
print("  interactions in scene %d real" % O.interactions.countReal())
print("  built in              %.3f s" % dt)
