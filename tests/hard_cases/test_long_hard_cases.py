"""The long hard-case suite (`scripts/test --hard`, ~10 min on 2 cores): full 100-cell impacts
with the quiet end criterion at high speeds, large steps and fixed landings, 1,000 cells, slivers,
a long rest, and a bit-identical repeat of the default impact."""
import json
import math
import unittest

import numpy as np
from yade import O

import bcm
from bcm.impact import ImpactSettings, TIMING_KEYS, collision_duration, run
from test_hard_cases import Sane

DT = collision_duration(1e-3, 2500, 70e9)


class FullImpacts(unittest.TestCase, Sane):
    def test_fast_impacts_of_the_default_particle(self):
        for v in (10.0, 20.0, 50.0):
            r = run(ImpactSettings(velocity=v), progress=None)
            self.assertSane(r, v)
            self.assertEqual(r["end_criterion"], "quiet")

    def test_large_steps(self):
        # 100 steps: at 10x and 100x the default step the fragments resting on the plane keep most steps at
        # the sweep limit (a rigid-cluster case), so the quiet criterion is slow to fire: stop at a fixed time
        for factor in (10, 100):
            r = run(ImpactSettings(velocity=6.0, dt=factor * DT, end_time=100 * factor * DT), progress=None)
            self.assertSane(r, 6.0)

    def test_fixed_landings(self):
        for landing in ("vertex", "edge", "face"):
            self.assertSane(run(ImpactSettings(velocity=6.0, landing=landing), progress=None), 6.0)

    def test_the_default_impact_is_bit_identical_when_repeated(self):
        a, b = [run(ImpactSettings(), progress=None) for _ in range(2)]
        for k in TIMING_KEYS:
            a.pop(k), b.pop(k)
        self.assertEqual(json.dumps(a), json.dumps(b))


class Tessellations(unittest.TestCase):
    def impact_steps(self, particle, v, steps):
        bcm.scene.place_above_plane(particle, velocity=(0, 0, -v))
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-4, max_sweeps=1000)
        O.dt = DT
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        for _ in range(steps):
            O.step()
        budget = bcm.scene.energy_budget(KE0)
        self.assertLess(budget["closure_error"], 1e-9)
        for b in O.bodies:
            self.assertTrue(all(math.isfinite(x) for x in b.state.pos))
        self.assertLess(O.engines[-1].maxPenetration, 0.5 * DT * 2 * v * math.sqrt(len(particle.cell_ids)))

    def test_clustered_seeds_make_slivers_and_tiny_faces(self):
        O.reset()
        rng = np.random.default_rng(7)
        seeds = np.concatenate([rng.uniform(-1.5e-4, 1.5e-4, (60, 3)), 2e-4 + rng.normal(0, 3e-6, (40, 3))])
        p = bcm.build_particle(seed_points=seeds.tolist())
        self.assertEqual(p.n_cells, 100)
        self.impact_steps(p, 6.0, 150)

    def test_a_thousand_cells(self):
        O.reset()
        p = bcm.build_particle(n_cells=1000, seed=1)
        self.impact_steps(p, 6.0, 5)


class LongRest(unittest.TestCase):
    def test_an_intact_particle_settles_and_rests_on_the_plane_without_drift(self):
        # Placed on one of its vertices, the particle tips over and settles on a face within ~2,800 steps of
        # 1e-5 s; then it must stay put.  Intact fragments as checked rigid bodies (rigidIntact): the same model
        # (the short suite compares it with the free cells), solved on the plane's points only.  Without it NLGS
        # stays at its 2000-sweep limit from step ~85 on (README, Benchmarks).
        O.reset()
        p = bcm.build_particle(n_cells=100, seed=2, orientation="random")
        bcm.scene.place_above_plane(p)
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-6, max_sweeps=2000, rigidIntact=True)
        O.dt = 1e-5
        O.trackEnergy = True
        for _ in range(3000):
            O.step()
        pos = [np.array(O.bodies[i].state.pos) for i in p.cell_ids]
        for _ in range(2500):
            O.step()
        drift = max(np.linalg.norm(np.array(O.bodies[i].state.pos) - x) for i, x in zip(p.cell_ids, pos))
        self.assertLess(drift, 1e-9 * p.diameter)
        budget = bcm.scene.energy_budget(0.0)
        self.assertLess(bcm.scene.kinetic_energy(), 1e-12 * abs(budget["gravWork"]) + 1e-30)
        self.assertLess(budget["closure_error"], 1e-9, budget)
        self.assertEqual(O.engines[-1].nFailed, 0)
        self.assertEqual(O.engines[-1].rigidCells, 100)


if __name__ == "__main__":
    unittest.main()
