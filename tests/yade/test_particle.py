"""Particle builder: exact tessellation into Polyhedra cells and cohesive interfaces (issue 3)."""
import math
import os
import unittest

import numpy as np
from yade import O
from yade.minieigenHP import Quaternion, Vector3

import bcm

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data")
ICOSAHEDRON_EDGE = 0.5e-3 / math.sin(2 * math.pi / 5)  # circumradius 0.5 mm
ICOSAHEDRON_VOLUME = 5.0 / 12.0 * (3 + math.sqrt(5)) * ICOSAHEDRON_EDGE ** 3


def world_vertices(body):
    R = np.array(body.state.ori.toRotationMatrix())
    return np.array([list(v) for v in body.shape.v]) @ R.T + np.array(body.state.pos)


class Volumes(unittest.TestCase):
    def setUp(self):
        O.reset()

    def test_cell_volumes_add_up_to_the_particle(self):
        for n in (1, 2, 10, 100, 1000):
            for seed in ((0, 1, 2) if n <= 100 else (0,)):
                O.reset()
                p = bcm.build_particle(n_cells=n, seed=seed)
                self.assertEqual(p.n_cells, n)
                self.assertLess(abs(p.volume / ICOSAHEDRON_VOLUME - 1), 1e-10, (n, seed))
                self.assertLess(abs(p.stats["hull_volume"] / ICOSAHEDRON_VOLUME - 1), 1e-12)
                # YADE's own volumes of the same cells
                yade_volume = math.fsum(O.bodies[i].shape.GetVolume() for i in p.cell_ids)
                self.assertLess(abs(yade_volume / ICOSAHEDRON_VOLUME - 1), 1e-10, (n, seed))
                for i in p.cell_ids:
                    b = O.bodies[i]
                    self.assertGreater(b.shape.GetVolume(), 0)
                    # our deterministic mass properties agree with YADE's own routine
                    self.assertAlmostEqual(b.state.mass / (2500 * b.shape.GetVolume()), 1, delta=1e-10)
                    yade_inertia = b.shape.GetInertia() * 2500
                    for k in range(3):
                        self.assertAlmostEqual(b.state.inertia[k] / yade_inertia[k], 1, delta=1e-10)
                self.assertAlmostEqual(p.mass / (2500 * ICOSAHEDRON_VOLUME), 1, delta=1e-10)


class Interfaces(unittest.TestCase):
    def setUp(self):
        O.reset()
        self.p = bcm.build_particle(n_cells=100, seed=3, orientation="random", center=(1e-3, 2e-3, -5e-4))

    def test_polygon_vertices_are_vertices_of_both_cells(self):
        # coordinates ~1e-3 m; YADE moved each shape to its principal axes, so allow a few ulps of that
        tol = 1e-12 * 1e-3
        for itf in self.p.interfaces:
            for bid in (itf.id1, itf.id2):
                verts = world_vertices(O.bodies[bid])
                for x in itf.polygon:
                    self.assertLess(np.linalg.norm(verts - np.array(x), axis=1).min(), tol)

    def test_normals_point_from_first_to_second_cell_and_areas_are_positive(self):
        for itf in self.p.interfaces:
            self.assertLess(itf.id1, itf.id2)
            self.assertGreater(itf.area, 0)
            c1, c2 = np.array(O.bodies[itf.id1].state.pos), np.array(O.bodies[itf.id2].state.pos)
            self.assertGreater(np.dot(itf.normal, c2 - c1), 0)
            self.assertAlmostEqual(np.linalg.norm(itf.normal), 1, delta=1e-14)

    def test_interactions_hold_the_geometry_in_body_frames(self):
        self.assertEqual(O.interactions.countReal(), len(self.p.interfaces))
        for itf, I in zip(self.p.interfaces, self.p.interactions()):
            self.assertIsInstance(I.geom, bcm.BondedInterfaceGeom)
            self.assertIsInstance(I.phys, bcm.BondedInterfacePhys)
            self.assertEqual(I.geom.area, itf.area)
            b1, b2 = O.bodies[itf.id1], O.bodies[itf.id2]
            world = [b1.state.pos + b1.state.ori * v for v in I.geom.polygon1]
            for a, b in zip(world, itf.polygon):
                self.assertLess((a - Vector3(*b)).norm(), 1e-18)
            self.assertLess((b1.state.ori * I.geom.normal1 - Vector3(*itf.normal)).norm(), 1e-14)
            self.assertLess((b2.state.pos + b2.state.ori * I.geom.centroid2 - Vector3(*itf.centroid)).norm(), 1e-18)
            self.assertEqual(I.phys.Cn, 1e6)

    def test_total_area_and_neighbour_count_are_plausible(self):
        self.assertAlmostEqual(self.p.total_interface_area, math.fsum(i.area for i in self.p.interfaces))
        # Poisson-Voronoi cells have ~15.5 faces in the bulk; clipping by the surface lowers the mean.
        self.assertTrue(9 < self.p.mean_neighbours < 15.5, self.p.mean_neighbours)

    def test_center_and_random_orientation(self):
        com = sum((O.bodies[i].state.pos * O.bodies[i].state.mass for i in self.p.cell_ids), Vector3.Zero) / self.p.mass
        self.assertLess((com - Vector3(1e-3, 2e-3, -5e-4)).norm(), 1e-15)
        self.assertGreater(self.p.orientation.angularDistance(Quaternion(1, 0, 0, 0)), 1e-3)


class Determinism(unittest.TestCase):
    def areas(self, seed, **kw):
        O.reset()
        return [i.area for i in bcm.build_particle(n_cells=50, seed=seed, **kw).interfaces]

    def test_same_seed_same_tessellation_bit_for_bit(self):
        self.assertEqual(self.areas(7), self.areas(7))
        self.assertEqual(self.areas(7, orientation="random"), self.areas(7, orientation="random"))

    def test_different_seeds_differ(self):
        self.assertNotEqual(self.areas(7), self.areas(8))


class Shapes(unittest.TestCase):
    def setUp(self):
        O.reset()

    def test_sphere_and_point_hull(self):
        p = bcm.build_particle(n_cells=20, shape="sphere", diameter=2e-3)
        self.assertAlmostEqual(p.diameter, 2e-3, delta=1e-15)
        self.assertTrue(0.9 * math.pi / 6 * 8e-9 < p.volume < math.pi / 6 * 8e-9)
        O.reset()
        cube = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
        p = bcm.build_particle(n_cells=8, shape=cube, diameter=None)
        self.assertAlmostEqual(p.volume, 1.0, delta=1e-12)

    def test_two_unit_cubes_share_one_interface_of_area_one(self):
        scale = 1e-3
        cubes = [[((x + dx) * scale, y * scale, z * scale) for x in (0, 1) for y in (0, 1) for z in (0, 1)] for dx in (0, 1)]
        p = bcm.build_cells(cubes)
        self.assertEqual(len(p.interfaces), 1)
        itf = p.interfaces[0]
        self.assertAlmostEqual(itf.area / scale ** 2, 1.0, delta=1e-12)
        self.assertLess(np.linalg.norm(np.array(itf.normal) - (1, 0, 0)), 1e-12)
        self.assertAlmostEqual(p.volume / scale ** 3, 2.0, delta=1e-12)

    def test_cells_touching_at_an_edge_are_not_bonded(self):
        cubes = [[(x + d, y + d, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)] for d in (0, 1)]
        self.assertEqual(len(bcm.build_cells(cubes).interfaces), 0)

    def test_neper_file(self):
        cells = bcm.read_tess(os.path.join(DATA, "two_cubes.tess"))
        self.assertEqual(len(cells), 2)
        p = bcm.build_cells([[(x * 1e-3, y * 1e-3, z * 1e-3) for x, y, z in c] for c in cells])
        self.assertEqual(len(p.interfaces), 1)
        self.assertAlmostEqual(p.interfaces[0].area, 1e-6, delta=1e-18)


class BadInput(unittest.TestCase):
    def setUp(self):
        O.reset()

    def assertRejected(self, argument, exc=ValueError, **kw):
        with self.assertRaises(exc) as ctx:
            bcm.build_particle(**kw)
        self.assertIn(argument, str(ctx.exception))
        self.assertEqual(len(O.bodies), 0, "a failed build must leave the scene untouched")
        self.assertEqual(len(O.interactions), 0)

    def test_arguments_are_named(self):
        self.assertRejected("n_cells", n_cells=0)
        self.assertRejected("n_cells", TypeError, n_cells=2.5)
        self.assertRejected("diameter", diameter=0)
        self.assertRejected("diameter", diameter=-1e-3)
        self.assertRejected("diameter", diameter=float("nan"))
        self.assertRejected("shape", shape="dodecahedron")
        self.assertRejected("shape", shape=[(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])  # flat
        self.assertRejected("shape", shape=[(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0.1, 0.1, 0.1)])  # point inside
        self.assertRejected("shape", shape=[(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, float("nan"))])
        self.assertRejected("center", center=(0, float("nan"), 0))
        self.assertRejected("orientation", orientation="upside down")
        self.assertRejected("orientation", orientation=Quaternion(2, 0, 0, 0))
        self.assertRejected("seed", seed=-1)
        self.assertRejected("material", TypeError, material="glass")

    def test_bad_cells(self):
        with self.assertRaises(ValueError) as ctx:
            bcm.build_cells([[(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]])
        self.assertIn("cell 0", str(ctx.exception))
        concave = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0.2, 0.2, 0.2)]
        with self.assertRaises(ValueError) as ctx:
            bcm.build_cells([[(x + 2, y, z) for x, y, z in concave[:4]], concave])
        self.assertIn("cell 1 is not convex", str(ctx.exception))
        self.assertEqual(len(O.bodies), 0)

    def test_bad_tess_files(self):
        with self.assertRaises(bcm.TessFormatError) as ctx:
            bcm.read_tess("/nonexistent/file.tess")
        self.assertIn("cannot read", str(ctx.exception))
        with self.assertRaises(bcm.TessFormatError):
            bcm.read_tess(os.path.join(DATA, "..", "README.md"))


if __name__ == "__main__":
    unittest.main()
