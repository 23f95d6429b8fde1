"""Contacts between cells that are not bonded (issue 5, part): common-plane detection in the solver."""
import math
import unittest

from yade import O
from yade.minieigenHP import Quaternion, Vector3

import bcm


def cube(a, offset=(0, 0, 0)):
    ox, oy, oz = offset
    return [(ox + x * a, oy + y * a, oz + z * a) for x in (0, 1) for y in (0, 1) for z in (0, 1)]


def cell_contacts():
    return [I for I in O.interactions if I.isReal and isinstance(I.geom, bcm.scene.CellCellGeom)]


class TwoFreeCubes(unittest.TestCase):
    a = 1e-3

    def collide(self, rotation=None, mu=0.0):
        O.reset()
        mat = bcm.BondedCellMat(density=1000, mu=mu)
        p = bcm.build_cells([cube(self.a), cube(self.a, (1.5 * self.a, 0, 0))], material=mat)
        self.assertEqual(len(p.interfaces), 0)
        A, B = [O.bodies[i] for i in p.cell_ids]
        if rotation is not None:
            B.state.ori = rotation * B.state.ori
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-12)
        O.dt = 1e-5
        O.trackEnergy = True
        v = 1.0
        B.state.vel = Vector3(-v, 0, 0)
        KE0 = bcm.scene.kinetic_energy()
        points = 0
        for _ in range(100):
            O.step()
            for I in cell_contacts():
                points = max(points, len(I.geom.points1))
                self.assertAlmostEqual(abs(I.geom.normal[0]), 1.0, delta=1e-9)  # along the approach, whatever the feature
                self.assertGreater(min(I.geom.gaps()), -0.5 * O.dt * v * 1.001)  # (1-θ) h |u_n|
        return A, B, KE0, points

    def test_face_to_face_is_a_plastic_collision(self):
        A, B, KE0, points = self.collide()
        self.assertEqual(points, 4)
        # e = 0: both move on together at v/2, half the kinetic energy is dissipated
        self.assertAlmostEqual(A.state.vel[0], -0.5, delta=1e-9)
        self.assertAlmostEqual(B.state.vel[0], -0.5, delta=1e-9)
        budget = bcm.scene.energy_budget(KE0)
        self.assertAlmostEqual(budget["collision"] / KE0, 0.5, delta=1e-9)
        self.assertLess(budget["closure_error"], 1e-12)

    def test_cells_apart_are_settled_by_their_last_separating_axis(self):
        O.reset()
        p = bcm.build_cells([cube(self.a), cube(self.a, (1.5 * self.a, 0, 0))], material=bcm.BondedCellMat(density=1000))
        A, B = [O.bodies[i] for i in p.cell_ids]
        # boxes enlarged by a cell size: the collider proposes the pair long before the cells touch
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-12, bound_margin=self.a)
        O.dt = 1e-5
        B.state.vel = Vector3(-1.0, 0, 0)
        O.step()
        for step in range(1, 40):  # the gap closes by 1e-5 m per step from 5e-4 m: still apart
            gap = (B.state.pos[0] - 0.5 * self.a) - (A.state.pos[0] + 0.5 * self.a)  # where the step detects them
            O.step()
            I = O.interactions[A.id, B.id]
            self.assertFalse(I.isReal)
            self.assertAlmostEqual(abs(I.geom.separatingAxis[0]), 1.0, delta=1e-12)
            # the separation then comes from the projections on that axis: the true gap, not a stale value
            self.assertAlmostEqual(I.geom.separation, gap, delta=1e-12)
        for _ in range(20):
            O.step()
        self.assertTrue(O.interactions[A.id, B.id].isReal)  # and they meet as before
        self.assertEqual(len(O.interactions[A.id, B.id].geom.points1), 4)

    def test_edge_to_face_gives_two_points(self):
        _, _, _, points = self.collide(Quaternion(Vector3(0, 0, 1), math.pi / 4))
        self.assertEqual(points, 2)

    def test_vertex_to_face_gives_one_point(self):
        q = Quaternion()
        q.setFromTwoVectors(Vector3(-1, -1, -1), Vector3(-1, 0, 0))  # a corner of B points at A's face
        _, _, _, points = self.collide(q)
        self.assertEqual(points, 1)


def failed_particle_on_plane():
    """A 20-cell particle whose interfaces all fail at the first step (G_f = 0), resting on the plane."""
    O.reset()
    p = bcm.build_particle(n_cells=20, seed=3, material=bcm.BondedCellMat(Gfn=0.0, Gft=0.0, mu=0.5))
    bcm.scene.place_above_plane(p)
    bcm.scene.add_plane(0.0, mu=0.5)
    O.engines = bcm.scene.engines(tolerance=1e-6, max_sweeps=2000)
    return p


class HeapOfFailedCells(unittest.TestCase):
    def test_particle_without_strength_collapses_without_interpenetration(self):
        p = failed_particle_on_plane()
        O.dt = 2e-5
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        for _ in range(300):
            O.step()
        self.assertEqual(O.engines[-1].nFailed, len(p.interfaces))
        worst = min([min(I.geom.gaps()) for I in O.interactions if I.isReal and len(I.geom.points1)] + [0.0])
        self.assertGreater(worst, -1e-3 * p.diameter, "cells interpenetrate")
        budget = bcm.scene.energy_budget(KE0)
        self.assertLess(budget["closure_error"], 1e-9)
        for name in ("collision", "friction"):
            self.assertGreaterEqual(budget[name], -1e-12 * abs(budget["gravWork"]), name)  # no energy created
        # collapsing: gravity's work goes mostly into collisions and friction (settling fully takes ~30 ms:
        # the long hard-case suite's business)
        self.assertGreater(budget["collision"] + budget["friction"], 0.3 * abs(budget["gravWork"]))


class StableHeap(unittest.TestCase):
    def test_particle_without_strength_settles_into_a_stable_heap(self):
        p = failed_particle_on_plane()
        O.dt = 4e-5
        O.trackEnergy = True
        vmax = 0.0
        for _ in range(3000):  # the last sliding cell stops after 75-105 ms (chaotic: the solver's round-off decides)
            O.step()
            vmax = max(vmax, max(O.bodies[i].state.vel.norm() + O.bodies[i].state.angVel.norm() * p.diameter for i in p.cell_ids))
        penetration = O.engines[-1].maxPenetration
        pos = [Vector3(O.bodies[i].state.pos) for i in p.cell_ids]
        for _ in range(200):
            O.step()
        budget = bcm.scene.energy_budget(0.0)
        self.assertLess(bcm.scene.kinetic_energy(), 1e-9 * abs(budget["gravWork"]))  # at rest
        self.assertLess(max((O.bodies[i].state.pos - x).norm() for i, x in zip(p.cell_ids, pos)), 1e-9 * p.diameter)  # no creep
        self.assertEqual(O.engines[-1].maxPenetration, penetration)  # penetration does not grow at rest
        # (1-θ) h |u_n|, u_n the relative approach speed of two cells: at most 2 vmax (vmax: fastest cell)
        self.assertLess(penetration, 0.5 * O.dt * 2 * vmax)
        self.assertLess(budget["closure_error"], 1e-9)
        for name in ("collision", "friction"):
            self.assertGreaterEqual(budget[name], 0.0, name)


class SlidingOnACell(unittest.TestCase):
    def test_block_sliding_on_a_fixed_cell_decelerates_at_mu_g(self):
        O.reset()
        a, mu, v0, g = 1e-3, 0.3, 0.02, 9.81
        p = bcm.build_cells([cube(4 * a, (-1.5 * a, -1.5 * a, -4 * a)), cube(a)], material=bcm.BondedCellMat(density=1000, mu=mu))
        self.assertEqual(len(p.interfaces), 1)  # the faces touch: make them a failed interface's contact instead
        base, block = [O.bodies[i] for i in p.cell_ids]
        O.interactions.erase(base.id, block.id)
        base.dynamic = False
        block.state.vel = Vector3(v0, 0, 0)
        O.engines = bcm.scene.engines(gravity=(0, 0, -g), tolerance=1e-12)
        O.dt = 1e-4
        x0 = block.state.pos[0]
        for k in range(1, int(v0 / (mu * g) / O.dt)):
            O.step()
            self.assertAlmostEqual(block.state.vel[0], v0 - mu * g * k * O.dt, delta=1e-9 * v0, msg="step %d" % k)
        self.assertEqual(len(cell_contacts()), 1)
        self.assertEqual(len(cell_contacts()[0].geom.points1), 4)
        self.assertLess(abs(block.state.pos[2] - 0.5 * a), 1e-12)


if __name__ == "__main__":
    unittest.main()
