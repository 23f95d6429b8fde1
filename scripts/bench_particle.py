"""Benchmark: time to build a bonded-cell particle (tessellation and body creation separately).

    scripts/yade-bcm -n -x scripts/bench_particle.py [N ...]      (default: 100 1000 10000)
"""
import sys
import time

import numpy as np
from yade import O

import bcm
from bcm import particle, shapes

sizes = [int(a) for a in sys.argv[1:]] or [100, 1000, 10000]
print("%8s %12s %14s %12s %10s %12s" % ("cells", "seeds [s]", "tessellate [s]", "bodies [s]", "total [s]", "neighbours"))
for n in sizes:
    O.reset()
    t0 = time.perf_counter()
    hull = shapes.icosahedron(1e-3)
    seeds = particle.uniform_seeds(n, hull, np.random.default_rng([0, 0]))
    t1 = time.perf_counter()
    tess = bcm.native.tessellate(seeds.tolist(), hull_points=hull.tolist())
    t2 = time.perf_counter()
    particle._populate_scene(tess, lambda p, rotate_only=False: p, bcm.BondedCellMat())
    t3 = time.perf_counter()
    print("%8d %12.3f %14.3f %12.3f %10.3f %12.2f" % (n, t1 - t0, t2 - t1, t3 - t2, t3 - t0, 2 * len(tess["interfaces"]) / n))
    sys.stdout.flush()
