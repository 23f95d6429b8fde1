"""Hard cases, short versions (the long ones: tests/hard_cases, `scripts/test --hard`): fast impacts,
large steps, fixed landings, degenerate particles, extreme materials, determinism."""
import json
import math
import unittest

import numpy as np
from yade import O

from bcm.impact import ImpactSettings, TIMING_KEYS, collision_duration, run

DT = collision_duration(1e-3, 2500, 70e9)


def impact(**kwargs):
    kwargs.setdefault("cells", 12)
    return run(ImpactSettings(**kwargs), progress=None)


class Sane:
    def assertSane(self, r, speed):
        """Finite outputs, the budget closes, no cell escapes, penetration within one step's approach;
        energy is not created beyond what an unconverged NLGS step may leave (10⁻⁶ W_k⁻)."""
        json.dumps(r, allow_nan=False)
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertLessEqual(r["W_k_plus"], (r["W_k_minus"] + r["W_gravity"]) * (1 + 1e-12))
        for name in ("W_friction", "W_collision", "W_f", "W_fracture_stored"):
            self.assertGreaterEqual(r[name], -1e-6 * r["W_k_minus"], name)
        reach = 2 * r["diameter"] + 2 * speed * r["simulated_time"]
        cells = [b for b in O.bodies if b.dynamic]
        for b in cells:
            self.assertTrue(all(math.isfinite(x) for x in b.state.pos) and b.state.pos.norm() < reach, "cell %d escaped" % b.id)
        # penetration <= (1-θ) h |u_n| of an approach; no cell can move faster than if it had all of W_k⁻
        fastest = math.sqrt(2 * r["W_k_minus"] / min(b.state.mass for b in cells))
        self.assertLess(r["max_penetration"], 0.5 * r["dt"] * 2 * fastest)


class FastImpacts(unittest.TestCase, Sane):
    def test_20_and_50_metres_per_second(self):
        for v in (20.0, 50.0):
            r = impact(velocity=v, end_time=30 * DT)
            self.assertSane(r, v)
            self.assertGreater(r["D_w"], 0.5)


class LargeSteps(unittest.TestCase, Sane):
    def test_ten_and_a_hundred_times_the_default_step(self):
        for factor in (10, 100):
            r = impact(velocity=6.0, dt=factor * DT, end_time=40 * factor * DT)
            self.assertSane(r, 6.0)
            self.assertEqual(r["steps"], 40)


class Landings(unittest.TestCase, Sane):
    def test_vertex_edge_and_face_landings(self):
        # the first step's plane contact points (of every cell touching) lie on one point, one line, one plane area
        for landing, rank in (("vertex", 0), ("edge", 1), ("face", 2)):
            impact(velocity=4.0, landing=landing, end_time=DT)
            points = np.array([list(p) for I in O.interactions if I.isReal and type(I.geom).__name__ == "CellPlaneGeom"
                               for p in I.geom.points2])
            spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False) if len(points) > 1 else np.zeros(3)
            self.assertEqual(int((spread > 1e-9 * 1e-3).sum()), rank, landing)
            self.assertSane(impact(velocity=4.0, landing=landing, end_time=30 * DT), 4.0)


class Degenerate(unittest.TestCase, Sane):
    def test_one_and_two_cells(self):
        one = impact(cells=1, velocity=5.0, end_time=20 * DT)
        self.assertSane(one, 5.0)
        self.assertEqual((one["N_interfaces"], one["N_f"], one["D_w"], one["omega"]), (0, 1, None, None))
        self.assertEqual((one["failed_interfaces"], one["marginal_interfaces"], one["peak_work_intact"], one["D_w_marginal"]),
                         ([], [], 0.0, None))
        self.assertLess(one["W_k_plus"], 0.5 * one["W_k_minus"])  # e = 0: the landing dissipates
        two = impact(cells=2, velocity=5.0, end_time=20 * DT)
        self.assertSane(two, 5.0)
        self.assertEqual(two["N_interfaces"], 1)


class Materials(unittest.TestCase, Sane):
    def test_no_friction_and_pure_tensile_fracture(self):
        self.assertSane(impact(velocity=8.0, mu=0.0, mu_plane=0.0, end_time=40 * DT), 8.0)
        r = impact(velocity=8.0, Ct=0.0, end_time=40 * DT)
        self.assertSane(r, 8.0)
        self.assertGreater(r["N_failed"], 0)

    def test_very_strong_interfaces_make_a_rigid_particle(self):
        r = impact(velocity=8.0, Cn=1e12, Ct=1e12, landing="face", end_time=40 * DT)
        self.assertSane(r, 8.0)
        self.assertEqual((r["N_failed"], r["N_f"]), (0, 1))
        # rigid: the cells keep their relative positions (no interface opens or slips)
        # (an interface that never left the rigid body, rigidIntact, has no law state: nothing opened)
        self.assertLess(max([max(abs(x) for x in I.phys.openings) for I in O.interactions if I.isReal and hasattr(I.phys, "openings")
                             and len(I.phys.openings)] + [0.0]), 1e-12)

    def test_no_and_huge_fracture_energy(self):
        weak = impact(velocity=6.0, Gfn=0.0, Gft=0.0, end_time=40 * DT)
        self.assertSane(weak, 6.0)
        strong = impact(velocity=6.0, Gfn=1e6, Gft=1e6, end_time=40 * DT)
        self.assertSane(strong, 6.0)
        self.assertEqual(strong["N_failed"], 0)
        self.assertGreater(weak["N_failed"], 0)

    def test_elastic_bounce_of_a_rigid_particle_keeps_its_kinetic_energy(self):
        r = impact(velocity=3.0, Cn=1e12, Ct=1e12, en=1.0, landing="face", end_time=20 * DT)
        self.assertSane(r, 3.0)
        self.assertGreater(r["e_k2"], 0.99)
        vz = [b.state.vel[2] for b in O.bodies if b.dynamic]
        self.assertGreater(min(vz), 0.0)  # every cell moves up


class Determinism(unittest.TestCase):
    def test_same_inputs_give_bit_identical_results(self):
        a, b = [impact(velocity=7.0, seed=4, end_time=60 * DT) for _ in range(2)]
        for k in TIMING_KEYS:
            a.pop(k), b.pop(k)
        self.assertEqual(json.dumps(a), json.dumps(b))


if __name__ == "__main__":
    unittest.main()
