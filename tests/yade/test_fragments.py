"""Fragment tracking (issue 5, part): components through intact interfaces, incremental splits."""
import math
import random
import unittest

import numpy as np
from yade import O
from yade.minieigenHP import Vector3

import bcm
from bcm.fragments import components, split


class Graphs(unittest.TestCase):
    def test_components_of_hand_made_graphs(self):
        self.assertEqual(components(4, []), [0, 1, 2, 3])
        self.assertEqual(components(5, [(3, 4), (0, 1)]), [0, 0, 1, 2, 2])
        self.assertEqual(components(4, [(0, 1), (1, 2), (2, 0), (3, 2)]), [0, 0, 0, 0])  # with a cycle

    def test_incremental_split_equals_full_recomputation(self):
        rng = random.Random(3)
        n = 60
        edges = list({tuple(sorted(rng.sample(range(n), 2))) for _ in range(150)})
        labels = components(n, edges)
        intact = list(edges)
        for step in range(12):
            # several failures in one step, possibly in different components
            failed = rng.sample(intact, min(len(intact), 1 + step % 4))
            affected = {labels[a] for a, b in failed}
            intact = [e for e in intact if e not in failed]
            labels = split(labels, intact, affected)
            self.assertEqual(labels, components(n, intact), "step %d" % step)


class OnAParticle(unittest.TestCase):
    def setUp(self):
        O.reset()
        self.p = bcm.build_particle(n_cells=30, seed=2, material=bcm.BondedCellMat(Gfn=0.0))

    def test_intact_particle_is_one_fragment_and_failed_one_is_all_cells(self):
        f = bcm.Fragments(self.p)
        self.assertEqual(f.count, 1)
        self.assertAlmostEqual(f.largest_fraction(), 1.0, delta=1e-15)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0))
        O.dt = 1e-7
        O.step()  # G_fn = 0: every interface fails at once
        self.assertEqual(f.update(), 30)
        self.assertAlmostEqual(math.fsum(f.masses()), self.p.mass, delta=1e-12 * self.p.mass)
        self.assertEqual(sorted(c for fr in f.fragments() for c in fr.cells), sorted(self.p.cell_ids))

    def test_rigid_motion_kinetic_energy_is_translation_plus_rotation(self):
        V, W = np.array([0.3, -0.1, 0.2]), np.array([50.0, -20.0, 80.0])
        c = np.mean([list(O.bodies[i].state.pos) for i in self.p.cell_ids], axis=0)
        for i in self.p.cell_ids:
            st = O.bodies[i].state
            st.vel = Vector3(*(V + np.cross(W, np.array(list(st.pos)) - c)))
            st.angVel = Vector3(*W)
        fr = bcm.Fragments(self.p).fragments()[0]
        self.assertLess(np.linalg.norm(fr.angular_velocity - W), 1e-9 * np.linalg.norm(W))
        self.assertAlmostEqual((fr.kinetic_translation + fr.kinetic_rotation) / fr.kinetic, 1.0, delta=1e-10)


if __name__ == "__main__":
    unittest.main()
