"""Moreau–Jean solver: closed-form cases, with NLGS and with the proximal Newton solver."""
import glob
import json
import math
import os
import subprocess
import tempfile
import unittest

from yade import O
from yade.minieigenHP import Matrix3, Quaternion, Vector3

import bcm
from bcm.impact import ImpactSettings

G = 9.81
REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def cube(a, offset=(0, 0, 0)):
    ox, oy, oz = offset
    return [(ox + x * a, oy + y * a, oz + z * a) for x in (0, 1) for y in (0, 1) for z in (0, 1)]


def solver():
    return O.engines[-1]


def world_inertia(b):
    R = b.state.ori.toRotationMatrix()
    I = b.state.inertia
    return R * Matrix3(I[0], 0, 0, 0, I[1], 0, 0, 0, I[2]) * R.transpose()


def drop_particle(n_cells, seed, velocity, gap, **engine_options):
    """A particle of n_cells cells just above the plane and falling at `velocity`, the engines set with these options,
    energies tracked: the particle and its kinetic energy at the start."""
    O.reset()
    p = bcm.build_particle(n_cells=n_cells, seed=seed, orientation="random")
    bcm.scene.place_above_plane(p, gap=gap, velocity=(0, 0, -velocity))
    bcm.scene.add_plane(0.0)
    O.engines = bcm.scene.engines(**engine_options)
    O.dt = 2e-7
    O.trackEnergy = True
    return p, bcm.scene.kinetic_energy()


class OnThePlane(unittest.TestCase):
    a = 1e-3

    def setUp(self):
        O.reset()
        self.mat = bcm.BondedCellMat(density=1000, mu=0.3)
        self.block = O.bodies[bcm.build_cells([cube(self.a)], material=self.mat).cell_ids[0]]
        self.plane = bcm.scene.add_plane(0.0, mu=0.4)
        O.dt = 1e-4
        O.trackEnergy = True

    def contact(self):
        I = O.interactions[self.block.id, self.plane]
        return I if I.isReal else None

    def test_resting_block_does_not_drift_and_carries_m_g_h(self):
        O.engines = bcm.scene.engines(tolerance=1e-13)
        pos0, ori0 = Vector3(self.block.state.pos), Quaternion(self.block.state.ori)
        m = self.block.state.mass
        for _ in range(300):
            O.step()
            total = sum(r[0] for r in self.contact().phys.impulses)
            self.assertAlmostEqual(total / (m * G * O.dt), 1.0, delta=1e-9)
        self.assertLess((self.block.state.pos - pos0).norm(), 1e-12 * self.a)
        self.assertLess(self.block.state.ori.angularDistance(ori0), 1e-12)
        self.assertEqual(solver().unconvergedSteps, 0)

    def test_sliding_block_decelerates_at_mu_g(self):
        O.engines = bcm.scene.engines(tolerance=1e-13)
        v0, mu = 0.05, 0.4  # the plane's material sets the friction of cell-plane contacts
        self.block.state.vel = Vector3(v0, 0, 0)
        x0 = self.block.state.pos[0]
        t_stop = v0 / (mu * G)
        n_stop = int(t_stop / O.dt)
        for k in range(1, n_stop + 20):
            O.step()
            expected = max(v0 - mu * G * k * O.dt, 0.0)
            self.assertAlmostEqual(self.block.state.vel[0], expected, delta=1e-9 * v0, msg="step %d" % k)
        distance = self.block.state.pos[0] - x0
        self.assertAlmostEqual(distance, v0 ** 2 / (2 * mu * G), delta=v0 * O.dt)  # exact but for the last step
        budget = bcm.scene.energy_budget(0.5 * self.block.state.mass * v0 ** 2)
        self.assertAlmostEqual(budget["friction"] / (0.5 * self.block.state.mass * v0 ** 2), 1.0, delta=1e-6)
        self.assertEqual(budget["frictionCells"], 0.0)  # all of it on the plane
        self.assertEqual(budget["friction"], budget["frictionPlane"])
        self.assertLess(budget["closure_error"], 1e-9)

    def test_drop_without_restitution_does_not_bounce(self):
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-13)
        v = 2.0
        self.block.state.vel = Vector3(0, 0, -v)  # touching the plane (gap 0) at the start
        KE = 0.5 * self.block.state.mass * v ** 2
        for _ in range(5):
            O.step()
            self.assertAlmostEqual(self.block.state.vel[2], 0.0, delta=1e-12 * v)
        budget = bcm.scene.energy_budget(KE)
        self.assertAlmostEqual(budget["collision"] / KE, 1.0, delta=1e-9)  # ½ m u_n² lost exactly
        self.assertLess(budget["closure_error"], 1e-12)

    def test_drop_with_restitution_rebounds_at_e_v(self):
        O.bodies[self.plane].mat = bcm.BondedCellMat(mu=0.4, en=0.5)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-13)
        v = 2.0
        self.block.state.vel = Vector3(0, 0, -v)
        O.step()
        self.assertAlmostEqual(self.block.state.vel[2], 0.5 * v, delta=1e-12 * v)
        KE = 0.5 * self.block.state.mass * v ** 2
        budget = bcm.scene.energy_budget(KE)
        self.assertAlmostEqual(budget["collision"] / KE, 1 - 0.25, delta=1e-9)

    def test_falling_block_lands_without_penetrating_beyond_the_stated_bound(self):
        O.engines = bcm.scene.engines(gravity=(0, 0, -G), tolerance=1e-12)
        self.block.state.pos += Vector3(0, 0, 1e-4)
        v_impact = math.sqrt(2 * G * 1e-4)
        for _ in range(200):
            O.step()
        self.assertAlmostEqual(self.block.state.vel.norm(), 0.0, delta=1e-9)
        # θ-method: penetration <= (1-θ) h |u_n| at impact
        self.assertLessEqual(solver().maxPenetration, 0.5 * O.dt * (v_impact + G * O.dt) * (1 + 1e-9))
        budget = bcm.scene.energy_budget(0.0)
        self.assertLess(budget["closure_error"], 1e-9)


class TwoBondedCells(unittest.TestCase):
    a = 1e-3
    engine_defaults = {}

    def build(self, Cn=1e6, Ct=1e6, Gfn=1.0, Gft=1.0, law="reversible", failure="interface", **engine_options):
        engine_options = dict(self.engine_defaults, **engine_options)
        O.reset()
        self.mat = bcm.BondedCellMat(density=1000, Cn=Cn, Ct=Ct, Gfn=Gfn, Gft=Gft, law=law, failure=failure)
        p = bcm.build_cells([cube(self.a), cube(self.a, (self.a, 0, 0))], material=self.mat)
        self.fixed, self.free = [O.bodies[i] for i in p.cell_ids]
        self.fixed.dynamic = False
        self.s = p.interfaces[0].area
        self.I = O.interactions[self.fixed.id, self.free.id]
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-13, **engine_options)
        O.dt = 1e-8
        O.trackEnergy = True

    def pull(self, direction, F):
        f = Vector3(*direction) * F
        O.forces.setPermF(self.free.id, f)
        # a shear force at the cell's centre would also bend the interface: cancel that moment
        lever = Vector3(self.a, 0.5 * self.a, 0.5 * self.a) - self.free.state.pos
        O.forces.setPermT(self.free.id, lever.cross(f))

    def test_no_motion_below_the_strength(self):
        self.build()
        self.pull((1, 0, 0), 0.9 * self.mat.Cn * self.s)
        pos0 = Vector3(self.free.state.pos)
        for _ in range(100):
            O.step()
        self.assertLess((self.free.state.pos - pos0).norm(), 1e-15 * self.a)
        self.assertFalse(self.I.phys.failed)
        self.assertEqual(max(self.I.phys.openings), 0.0)

    def run_to_failure(self, direction, strength, G_f, state_of):
        F = 1.5 * strength * self.s
        self.pull(direction, F)
        m, h = self.free.state.mass, O.dt
        k = 0
        while not self.I.phys.failed:
            O.step()
            k += 1
            if not self.I.phys.failed:
                # discrete Δ(k) = h² (F - C s)/m · k(k+1)/2  →  (F - C s) t²/(2m) as h → 0
                expected = h * h * (F - strength * self.s) / m * k * (k + 1) / 2
                for d in state_of(self.I.phys):
                    self.assertAlmostEqual(d / expected, 1.0, delta=1e-8, msg="step %d" % k)
            self.assertLess(k, 10000)
        # fails at the first step where C Δ >= G_f
        k_expected = next(j for j in range(1, 10000) if strength * h * h * (F - strength * self.s) / m * j * (j + 1) / 2 >= G_f)
        self.assertEqual(k, k_expected)
        self.assertAlmostEqual(self.I.phys.fractureEnergy / (G_f * self.s), 1.0, delta=3.0 / k)
        self.assertAlmostEqual(solver().paperFractureEnergy, G_f * self.s, delta=1e-12 * G_f * self.s)
        # free flight afterwards: the force alone accelerates the cell (the torque that kept the force's line
        # on the interface would now spin the cell into its neighbour)
        O.forces.setPermT(self.free.id, Vector3.Zero)
        v = Vector3(self.free.state.vel)
        for _ in range(10):
            O.step()
        dv = (self.free.state.vel - v).dot(Vector3(*direction))
        self.assertAlmostEqual(dv / (10 * h * F / m), 1.0, delta=1e-9)
        return k

    def test_tension_opens_at_Cn_and_fails_at_Gfn(self):
        self.build()
        self.run_to_failure((1, 0, 0), self.mat.Cn, self.mat.Gfn, lambda p: p.openings)
        self.assertEqual(self.I.phys.failureMode, 1)
        budget = bcm.scene.energy_budget(0.0)
        self.assertLess(budget["closure_error"], 1e-9)

    def test_shear_slips_at_Ct_and_fails_at_Gft(self):
        self.build(Cn=5e6, Ct=1e6, Gfn=10.0, Gft=0.5)
        self.run_to_failure((0, 1, 0), self.mat.Ct, self.mat.Gft, lambda p: [s.norm() for s in p.slips])
        self.assertEqual(self.I.phys.failureMode, 2)

    def open_then_push_back(self, law):
        self.build(law=law)
        self.pull((1, 0, 0), 1.5 * self.mat.Cn * self.s)
        for _ in range(5):
            O.step()
        opened = list(self.I.phys.openings)
        self.pull((1, 0, 0), -0.5 * self.mat.Cn * self.s)
        for _ in range(50):
            O.step()
        return opened, list(self.I.phys.openings), bcm.scene.energy_budget(0.0)

    def test_plastic_opening_is_kept_when_the_motion_reverses(self):
        opened, after, budget = self.open_then_push_back("plastic")
        self.assertGreater(min(opened), 0)
        self.assertFalse(self.I.phys.failed)
        self.assertGreaterEqual(min(a - o for a, o in zip(after, opened)), 0)  # kept (it grew while decelerating)
        self.assertLess(abs(self.free.state.vel[0]), 1e-12)  # stuck where it is: an opened point does not close
        self.assertEqual(budget["interfaceStored"], 0.0)
        # the work C_n s Δ_n is dissipated, and is all the interface did
        self.assertAlmostEqual(budget["plastic"] / (self.mat.Cn * self.s * max(after)), 1.0, delta=1e-9)
        self.assertAlmostEqual(self.I.phys.plasticWork, budget["plastic"], delta=1e-15)
        self.assertLess(budget["closure_error"], 1e-9)

    def test_reversible_opening_closes_when_the_motion_reverses(self):
        opened, after, budget = self.open_then_push_back("reversible")
        self.assertGreater(min(opened), 0)
        self.assertEqual(max(after), 0.0)  # pulled back shut
        self.assertEqual(budget["plastic"], 0.0)
        self.assertLess(budget["closure_error"], 1e-9)

    def test_peak_work_remembers_an_opening_that_closed(self):
        self.build()
        widest = 0.0
        for force, steps in ((1.5, 5), (-0.5, 50)):  # opened, then pulled back shut
            self.pull((1, 0, 0), force * self.mat.Cn * self.s)
            for _ in range(steps):
                O.step()
                widest = max(widest, max(self.I.phys.openings))
        self.assertEqual(self.I.phys.Gn, 0.0)  # shut again: the final work says nothing of it
        self.assertFalse(self.I.phys.failed)
        # a uniform pull opens every point alike: G_n = C_n Δ_n at the widest opening, a fraction of G_fn
        self.assertGreater(widest, 0.0)
        self.assertAlmostEqual(self.I.phys.peakWork / (self.mat.Cn * widest / self.mat.Gfn), 1.0, delta=1e-12)
        self.assertLess(self.I.phys.peakWork, 1.0)

    def test_peak_work_reaches_one_when_the_interface_fails(self):
        self.build()
        self.run_to_failure((1, 0, 0), self.mat.Cn, self.mat.Gfn, lambda p: p.openings)
        self.assertGreaterEqual(self.I.phys.peakWork, 1.0)

    def test_invalid_law_reading_is_rejected_by_name(self):
        with self.assertRaises(ValueError) as ctx:
            bcm.BondedCellMat(law="elastic")
        self.assertIn("BondedCellMat.law", str(ctx.exception))

    def test_vertex_placement_puts_a_point_at_each_corner_with_equal_shares(self):
        self.build(point_placement="vertices")
        O.step()
        g = self.I.geom
        self.assertEqual(len(g.points1), 4)
        for w in g.weights:
            self.assertAlmostEqual(w / (self.s / 4), 1.0, delta=1e-12)
        for p in g.points1:  # the corners of the shared face x = a
            self.assertAlmostEqual(p[0], self.a, delta=1e-15)
            self.assertTrue(all(min(abs(c), abs(c - self.a)) < 1e-15 for c in (p[1], p[2])))
        # a uniform pull still fails the interface when C_n Δ_n reaches G_fn
        self.run_to_failure((1, 0, 0), self.mat.Cn, self.mat.Gfn, lambda p: p.openings)

    def test_invalid_point_placement_and_failure_are_rejected_by_name(self):
        with self.assertRaises(ValueError) as ctx:
            bcm.scene.engines(point_placement="corners")
        self.assertIn("point_placement", str(ctx.exception))
        with self.assertRaises(ValueError) as ctx:
            bcm.BondedCellMat(failure="cell")
        self.assertIn("BondedCellMat.failure", str(ctx.exception))

    def test_uniform_pull_fails_all_points_in_the_same_step_with_per_point_failure(self):
        steps = {}
        for failure in ("interface", "point"):
            self.build(failure=failure)
            self.assertEqual(self.I.phys.pointFailure, failure == "point")
            steps[failure] = self.run_to_failure((1, 0, 0), self.mat.Cn, self.mat.Gfn, lambda p: p.openings)
            self.assertEqual(list(self.I.phys.failedPoints), [1, 1, 1])
            self.assertEqual(solver().nFailedPoints, 3 if failure == "point" else 0)
            self.assertAlmostEqual(solver().failedArea / self.s, 1.0, delta=1e-12)
            self.assertLess(bcm.scene.energy_budget(0.0)["closure_error"], 1e-9)
        self.assertEqual(steps["interface"], steps["point"])

    def test_hinge_opening_fails_its_most_open_point_first(self):
        self.build(failure="point")
        # pull at the interface's top edge: the interface opens like a hinge, most at its top
        F = 1.2 * self.mat.Cn * self.s
        f = Vector3(F, 0, 0)
        O.forces.setPermF(self.free.id, f)
        O.forces.setPermT(self.free.id, (Vector3(self.a, 0.5 * self.a, self.a) - self.free.state.pos).cross(f))
        before = None
        for k in range(20000):
            O.step()
            if solver().nFailedPoints:
                break
            before = list(self.I.phys.openings)
        failed = [k for k, f in enumerate(self.I.phys.failedPoints) if f]
        self.assertTrue(failed, "no point failed")
        self.assertEqual(failed, [max(range(len(before)), key=lambda k: before[k])])
        self.assertFalse(self.I.phys.failed)  # its siblings still hold
        self.assertGreater(len(self.I.phys.openings), len(failed))
        self.assertEqual(self.I.phys.state, 1)
        self.assertAlmostEqual(solver().failedArea / (self.s / 3), 1.0, delta=1e-12)
        self.assertAlmostEqual(solver().paperFractureEnergy / (self.mat.Gfn * self.s / 3), 1.0, delta=1e-12)
        # the whole interface goes later, point by point, and the budget closes all along
        for k in range(20000):
            O.step()
            if self.I.phys.failed:
                break
        self.assertTrue(self.I.phys.failed)
        self.assertEqual(solver().nFailedPoints, 3)
        self.assertAlmostEqual(solver().failedArea / self.s, 1.0, delta=1e-12)
        budget = bcm.scene.energy_budget(0.0)
        self.assertAlmostEqual(budget["fracture"], self.I.phys.fractureEnergy, delta=1e-12 * budget["fracture"])
        self.assertLess(budget["closure_error"], 1e-9)

    def test_zero_fracture_energy_fails_at_once(self):
        self.build(Gfn=0.0)
        O.step()
        self.assertTrue(self.I.phys.failed)
        self.assertEqual(solver().nFailed, 1)



class TwoBondedCellsWithKeptBlocks(TwoBondedCells):
    """The same closed-form answers with the interface's Delassus blocks kept for 25 steps (delassusEvery): the law's
    solution does not depend on the block its local solves use."""
    engine_defaults = {"delassusEvery": 25}

    def test_blocks_are_kept_between_recomputations(self):
        self.build()
        self.pull((1, 0, 0), 0.5 * self.mat.Cn * self.s)
        kept = []
        for _ in range(30):
            O.step()
            kept.append(solver().keptBlocks)
        points = solver().nPoints
        self.assertGreater(points, 0)
        # computed in the first step and again in the 26th, kept in the others
        self.assertEqual(kept, [0] + [points] * 24 + [0] + [points] * 4)
        with self.assertRaisesRegex(ValueError, "delassusEvery"):
            solver().delassusEvery = 0
        self.assertEqual(solver().delassusEvery, 25)

class FreeFlight(unittest.TestCase):
    def test_tumbling_cell_conserves_momenta(self):
        O.reset()
        p = bcm.build_particle(n_cells=3, seed=4)
        for I in O.interactions:
            O.interactions.erase(I.id1, I.id2)
        b = O.bodies[p.cell_ids[0]]
        for i in p.cell_ids[1:]:
            O.bodies[i].dynamic = False
            O.bodies[i].state.pos += Vector3(1, 0, 0)  # out of the way
        b.state.vel = Vector3(0.1, -0.2, 0.3)
        b.state.angVel = Vector3(300, -500, 800)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0))
        O.dt = 1e-6
        P0 = b.state.mass * b.state.vel
        L0 = world_inertia(b) * b.state.angVel
        for _ in range(1000):
            O.step()
        self.assertLess((b.state.mass * b.state.vel - P0).norm(), 1e-14 * P0.norm())
        L = world_inertia(b) * b.state.angVel
        self.assertLess((L - L0).norm(), 1e-12 * L0.norm())


class PrescribedMotion(unittest.TestCase):
    def test_blocked_dofs_keep_their_velocity(self):
        O.reset()
        b = O.bodies[bcm.build_cells([cube(1e-3)]).cell_ids[0]]
        b.state.blockedDOFs = "xXYZ"
        b.state.vel = Vector3(0.1, 0, 0)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0))
        O.dt = 1e-5
        F = Vector3(1e-3, 2e-3, 0)
        O.forces.setPermF(b.id, F)
        O.forces.setPermT(b.id, Vector3(1e-6, 0, 0))
        for _ in range(10):
            O.step()
        self.assertEqual(b.state.vel[0], 0.1)  # blocked: prescribed velocity, force ignored
        self.assertAlmostEqual(b.state.vel[1] / (10 * O.dt * F[1] / b.state.mass), 1, delta=1e-12)
        self.assertEqual(b.state.angVel.norm(), 0.0)

    def test_non_dynamic_body_is_not_moved_by_contacts(self):
        O.reset()
        p = bcm.build_cells([cube(1e-3), cube(1e-3, (1e-3, 0, 0))])
        base = O.bodies[p.cell_ids[0]]
        base.dynamic = False
        O.engines = bcm.scene.engines(gravity=(0, 0, -G))
        O.dt = 1e-5
        pos = Vector3(base.state.pos)
        for _ in range(10):
            O.step()
        self.assertEqual(base.state.pos, pos)


class ImpactOfAParticle(unittest.TestCase):
    def drop(self):
        O.reset()
        p = bcm.build_particle(n_cells=100, seed=1, orientation="random")
        bcm.scene.place_above_plane(p, gap=2e-6, velocity=(0, 0, -6.0))
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-4, max_sweeps=300)
        O.dt = 2e-7
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        for _ in range(40):
            O.step()
        return p, bcm.scene.energy_budget(KE0)

    def test_budget_closes_and_runs_are_identical(self):
        p, budget = self.drop()
        for name in bcm.scene.ENERGY_TERMS:
            self.assertTrue(math.isfinite(budget[name]), name)
        self.assertLess(budget["closure_error"], 1e-9, budget)
        self.assertGreater(solver().nFailed, 0)
        state1 = [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) for i in p.cell_ids]
        _, budget2 = self.drop()
        state2 = [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) for i in p.cell_ids]
        self.assertEqual(state1, state2)
        self.assertEqual(budget["fracture"], budget2["fracture"])


class Diagnostics(unittest.TestCase):
    def test_history_and_dumped_problems_describe_the_steps_solved(self):
        O.reset()
        p = bcm.build_particle(n_cells=12, seed=2, orientation="random")
        bcm.scene.place_above_plane(p, gap=1e-6, velocity=(0, 0, -5.0))
        bcm.scene.add_plane(0.0)
        # every cell free: one solve per step (a refused rigid check solves a step twice; history keeps the last)
        O.engines = bcm.scene.engines(tolerance=1e-6, max_sweeps=5000, rigidIntact=False)
        O.dt = 2e-7
        s = solver()
        with tempfile.TemporaryDirectory() as folder:
            s.recordHistory, s.dumpFile, s.dumpSweepsAbove = True, os.path.join(folder, "step"), 20
            hard = []
            for _ in range(8):
                O.step()
                self.assertEqual(len(s.history), s.sweeps)
                self.assertEqual(len(s.lawHistory), s.sweeps)
                if s.sweeps > 20:
                    hard.append((O.iter - 1, s.nPoints))
            self.assertTrue(hard)
            self.assertEqual(sorted(glob.glob(os.path.join(folder, "step.*"))), sorted(os.path.join(folder, "step.%d" % i) for i, _ in hard))
            for i, points in hard:
                with open(os.path.join(folder, "step.%d" % i)) as f:
                    self.assertEqual(f.readline().split()[:2], ["bcm-problem", "3"])
                    lines = f.read().splitlines()
                self.assertIn("points %d" % points, lines)


    def test_a_step_solved_with_kept_blocks_replays_bit_for_bit(self):
        # the dumped problem carries the blocks the engine used, not blocks computed again from the bodies
        tool = os.path.join(os.environ.get("BCM_BUILD_DIR", os.path.join(REPO, "build")), "bcm_solve_problem")
        p, _ = drop_particle(12, 2, 5.0, 1e-6, tolerance=1e-6, max_sweeps=5000, rigidIntact=False, delassusEvery=50)
        s = solver()
        with tempfile.TemporaryDirectory() as folder:
            s.dumpFile, s.dumpSweepsAbove = os.path.join(folder, "step"), 0
            engine = {}
            for _ in range(6):
                O.step()
                engine[O.iter - 1] = (s.sweeps, s.keptBlocks)
            self.assertGreater(engine[5][1], 0)
            for i, (sweeps, kept) in engine.items():
                replay = json.loads(subprocess.run([tool, os.path.join(folder, "step.%d" % i)], capture_output=True, text=True, check=True).stdout)
                self.assertEqual(replay["sweeps"], sweeps, "step %d (%d kept blocks)" % (i, kept))
                # the laws' residual of the warm start: above the tolerance wherever the step needed sweeps past its first
                if sweeps > 1:
                    self.assertGreater(replay["start_law_residual"], 1e-6, "step %d" % i)


class WarmStartAndDomains(unittest.TestCase):
    def drop(self, material=None, cells=30, steps=30, tolerance=1e-8, **solver_options):
        O.reset()
        p = bcm.build_particle(n_cells=cells, seed=2, orientation="random", material=material)
        bcm.scene.place_above_plane(p, gap=1e-6, velocity=(0, 0, -5.0))
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=tolerance, max_sweeps=20000, **solver_options)
        O.dt = 2e-7
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        for _ in range(steps):
            O.step()
        state = [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) for i in p.cell_ids]
        return state, bcm.scene.energy_budget(KE0)

    def test_extrapolated_warm_start_reaches_the_same_solution(self):
        # interfaces that open and slip at their caps but cannot fail (G_f large), so that no failure makes the
        # runs diverge (12 cells, 20 steps): both starts must end near a run
        # at a tolerance 1000 times tighter
        tough = lambda: bcm.BondedCellMat(Gfn=1e3, Gft=1e3)
        run = lambda order, tol: self.drop(material=tough(), cells=12, steps=20, tolerance=tol, warmStartOrder=order)
        reference, _ = run(1, 1e-10)
        self.assertGreater(solver().nAtThreshold, 0)
        plain, _ = run(1, 1e-7)
        extrapolated, budget = run(2, 1e-7)
        self.assertLess(budget["closure_error"], 1e-9, budget)
        error = lambda state: max(abs(a - b) for x, y in zip(state, reference) for a, b in zip(x[3:], y[3:]))
        # within what tolerance 1e-7 leaves of 5 m/s, for both starts; not compared with each other: either error
        # moves by orders of magnitude with round-off (the plain start's: 2e-4 and 8e-7 m/s in two builds)
        self.assertLess(max(error(extrapolated), error(plain)), 1e-3, (error(extrapolated), error(plain)))
        # the older impulses follow the points: an interaction's list has its points' count
        for i in O.interactions:
            if i.isReal and i.phys.olderImpulses:
                self.assertEqual(len(i.phys.olderImpulses), len(i.phys.impulses))

    def test_domains_results_do_not_depend_on_threads(self):
        one, budget = self.drop(domains=4, threads=1)
        two, _ = self.drop(domains=4, threads=2)
        self.assertEqual(one, two)
        self.assertLess(budget["closure_error"], 1e-9, budget)
        # the domains did change the sweeps' order: another iterate than one domain's
        self.assertNotEqual(one, self.drop()[0])


class RigidFragments(unittest.TestCase):
    """Fragments moving as one rigid body once their cells have seen no failure for rigidAfter steps."""

    def shatter(self, steps, after_step=None, **solver_options):
        p, KE0 = drop_particle(30, 2, 20.0, 1e-6, tolerance=1e-4, max_sweeps=3000, **solver_options)
        history = []
        for _ in range(steps):
            O.step()
            history.append(({i: tuple(O.bodies[i].state.pos) for i in p.cell_ids}, list(solver().rigidOf)))
            if after_step:
                after_step()
        return p, history, bcm.scene.energy_budget(KE0)

    def test_rigid_fragments_keep_their_shape_and_the_budget_closes(self):
        p, history, budget = self.shatter(steps=80, rigidAfter=10, rigidWakeSpeed=1e3)
        self.assertGreater(solver().nFailed, 0)
        self.assertGreater(solver().rigidCells, 0)
        self.assertLess(budget["closure_error"], 1e-9, budget)
        for name in bcm.scene.ENERGY_TERMS:
            self.assertTrue(math.isfinite(budget[name]), name)
        # two cells of one rigid fragment keep their distance to round-off while it moves as one body
        (before, rigid), (after, rigid_after) = history[-20], history[-1]
        pairs = [(i, j) for i in p.cell_ids for j in p.cell_ids if i < j and rigid[i] >= 0 and rigid[i] == rigid[j] == rigid_after[i] == rigid_after[j]]
        self.assertTrue(pairs)
        moved = max((Vector3(*after[i]) - Vector3(*before[i])).norm() for i, _ in pairs)
        self.assertGreater(moved, 1e-7)
        for i, j in pairs:
            d0 = (Vector3(*before[i]) - Vector3(*before[j])).norm()
            d1 = (Vector3(*after[i]) - Vector3(*after[j])).norm()
            self.assertLess(abs(d1 - d0), 1e-12 * d0, (i, j))
        # their intact interfaces no longer change, and nothing fails inside them
        frozen = [(I.id1, I.id2, tuple(I.phys.openings)) for I in O.interactions
                  if I.isReal and isinstance(I.phys, bcm.BondedInterfacePhys) and rigid_after[I.id1] >= 0 and rigid_after[I.id1] == rigid_after[I.id2]]
        self.assertTrue(frozen)
        for _ in range(5):
            O.step()
        for id1, id2, openings in frozen:
            self.assertEqual(tuple(O.interactions[id1, id2].phys.openings), openings)

    def test_a_fragment_about_to_be_hit_moves_on_its_own_cells(self):
        # after each step: a cell with a contact touching within the next step at a relative speed above
        # rigidWakeSpeed (to another rigid fragment, a free cell or the plane) must not be in a rigid fragment then
        wake, hits, rigid_steps = 0.05, [], []

        def check():
            rigid_of = solver().rigidOf
            rigid_steps.append(max(rigid_of) >= 0)
            for I in O.interactions:
                g = I.geom
                if not I.isReal or not len(g.points1):
                    continue
                r1 = rigid_of[I.id1] if I.id1 < len(rigid_of) else -1
                r2 = rigid_of[I.id2] if I.id2 < len(rigid_of) else -1
                if r1 == r2 and r1 >= 0:
                    continue
                s1, s2 = O.bodies[I.id1].state, O.bodies[I.id2].state
                for k, gap in enumerate(g.gaps()):
                    v1 = s1.vel + s1.angVel.cross(g.points1[k] - s1.pos)
                    v2 = s2.vel + s2.angVel.cross(g.points2[k] - s2.pos)
                    un = (v2 - v1).dot(g.normal)
                    if (v2 - v1).norm() > wake and gap + 2 * O.dt * un <= 0:
                        hits.append((O.iter, I.id1, I.id2, r1, r2))

        self.shatter(steps=80, after_step=check, rigidAfter=10, rigidWakeSpeed=wake)
        self.assertTrue(any(rigid_steps))  # some fragments were rigid, and
        self.assertTrue(hits)              # some contacts closed fast: none of them on a rigid fragment's cell
        self.assertEqual([h for h in hits if h[3] >= 0 or h[4] >= 0], [])

    def test_a_collision_restarts_the_count_when_asked(self):
        # rigidWakeRestarts: a fragment woken by a contact closing fast is not rigid again before rigidAfter steps
        # have passed since that wake (without it, it may be at the next step): fewer rigid cell-steps
        def run(options):
            since, rigid_cells = [], []

            def check():
                s = solver()
                rigid_cells.append(s.rigidCells)
                since.extend(O.iter - w for r, w in zip(s.rigidOf, s.lastWakeIter) if r >= 0 and w >= 0)
            self.shatter(steps=80, after_step=check, rigidAfter=10, rigidWakeSpeed=0.05, **options)
            return since, sum(rigid_cells), list(solver().lastWakeIter)
        since, rigid, wakes = run(dict(rigidWakeRestarts=True))
        self.assertTrue(any(w >= 0 for w in wakes))
        self.assertTrue(since)  # fragments that were woken became rigid again, but not too soon
        self.assertGreaterEqual(min(since), 10)
        since_off, rigid_off, wakes_off = run({})
        self.assertEqual((since_off, wakes_off), ([], []))
        self.assertLess(rigid, rigid_off)

    def test_off_by_default_and_an_intact_particle_stays_free(self):
        self.assertEqual(bcm.MoreauJeanSolver().rigidAfter, 0)
        O.reset()
        p = bcm.build_particle(n_cells=12, seed=1)
        bcm.scene.place_above_plane(p, gap=0.0)
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-6, max_sweeps=2000, rigidAfter=1, rigidIntact=False)
        O.dt = 2e-7
        for _ in range(10):
            O.step()
        self.assertEqual(solver().nFailed, 0)
        self.assertEqual(solver().rigidCells, 0)
        # the wake rule: the engine's old one by default, impact.py's measured one (docs/benchmarks.md)
        self.assertFalse(bcm.MoreauJeanSolver().rigidWakeRestarts)
        self.assertTrue(ImpactSettings().rigid_wake_restarts)
        with self.assertRaisesRegex(TypeError, "rigid_wake_restarts = 1: expected True or False"):
            ImpactSettings(rigid_wake_restarts=1).checked()

    def test_an_unbroken_particle_counts_from_the_first_step_when_asked(self):
        # rigidAfterUnbroken: a particle that never failed becomes one rigid body rigidAfter steps after the engine's
        # first step (not before), and the energy budget still closes
        p, KE0 = drop_particle(12, 1, 0.2, 0.0, tolerance=1e-6, max_sweeps=2000, rigidAfter=4, rigidAfterUnbroken=True, rigidIntact=False)
        rigid = []
        for _ in range(10):
            O.step()
            rigid.append(solver().rigidCells)
        self.assertEqual(solver().nFailed, 0)
        self.assertEqual(solver().firstStep, 0)
        self.assertEqual(rigid[:4], [0] * 4)
        self.assertEqual(rigid[-1], len(p.cell_ids))
        self.assertLess(bcm.scene.energy_budget(KE0)["closure_error"], 1e-9)


class IntactFragmentsAsRigidBodies(unittest.TestCase):
    """rigidIntact: an intact fragment none of whose points opened or slipped is solved as one rigid body and kept
    so only if the inner impulses that hold it together lie inside their caps; else the step is solved again free."""
    a = 1e-3

    def pair(self, F, steps, **solver_options):
        # two free cubes bonded through x = a, pulled apart by ±F C s along the line through their centres from the
        # second step on
        O.reset()
        mat = bcm.BondedCellMat(density=1000, Cn=1e6, Ct=1e6, Gfn=1.0, Gft=1.0)
        p = bcm.build_cells([cube(self.a), cube(self.a, (self.a, 0, 0))], material=mat)
        left, right = [O.bodies[i] for i in p.cell_ids]
        s = p.interfaces[0].area
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-13, **solver_options)
        O.dt = 1e-8
        O.trackEnergy = True
        O.step()
        O.forces.setPermF(left.id, Vector3(-F * mat.Cn * s, 0, 0))
        O.forces.setPermF(right.id, Vector3(F * mat.Cn * s, 0, 0))
        for _ in range(steps - 1):
            O.step()
        I = O.interactions[left.id, right.id]
        return mat, s, I, [tuple(b.state.pos) for b in (left, right)]

    def test_a_pair_below_its_strength_moves_as_one_body_held_by_the_pull(self):
        mat, s, I, pos = self.pair(0.9, 20, rigidIntact=True)
        self.assertEqual((solver().rigidChecks, solver().rigidRefused, solver().rigidCells), (20, 0, 2))  # from the first step
        self.assertFalse(any(I.phys.openings))
        # the interface's points carry the pull, in tension, shared as their areas
        self.assertAlmostEqual(sum(r[0] for r in I.phys.impulses) / (-0.9 * mat.Cn * s * O.dt), 1.0, delta=1e-9)
        _, _, _, free = self.pair(0.9, 20)
        for x, y in zip(pos, free):
            self.assertLess((Vector3(*x) - Vector3(*y)).norm(), 1e-12 * self.a)

    def test_a_pair_pulled_beyond_its_strength_opens_as_in_the_full_model(self):
        _, _, I, pos = self.pair(1.5, 6, rigidIntact=True)
        # refused at the pull; then open, held by tangential impulses alone, which cannot carry it: refused again when
        # tried, after 1 and 2 steps
        self.assertEqual((solver().rigidChecks, solver().rigidRefused), (4, 3))
        openings = tuple(I.phys.openings)
        self.assertGreater(min(openings), 0.0)
        _, _, I, free = self.pair(1.5, 6)
        self.assertEqual(openings, tuple(I.phys.openings))
        self.assertEqual(pos, free)

    @staticmethod
    def particle_on_the_plane(rigid=True):
        # a 12-cell particle placed on the plane, about to settle (1e-5 s steps, tight tolerance)
        O.reset()
        p = bcm.build_particle(n_cells=12, seed=1, orientation="random")
        bcm.scene.place_above_plane(p)
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-8, max_sweeps=20000, rigidIntact=rigid)
        O.dt = 1e-5
        return p

    def test_a_particle_resting_on_the_plane_moves_as_the_full_model(self):
        def rest(rigid):
            p = self.particle_on_the_plane(rigid)
            O.trackEnergy = True
            start = [Vector3(O.bodies[i].state.pos) for i in p.cell_ids]
            for _ in range(30):
                O.step()
            return p, start, [Vector3(O.bodies[i].state.pos) for i in p.cell_ids], bcm.scene.energy_budget(0.0)

        p, start, pos, budget = rest(True)
        self.assertEqual((solver().rigidChecks, solver().rigidRefused, solver().rigidCells), (30, 0, 12))
        self.assertLess(budget["closure_error"], 1e-9, budget)
        _, _, free, _ = rest(False)
        # it settles on the plane (moves), and as the full model does to the time discretisation: a rigid body's
        # cells turn about its centre, free cells advance along their own velocities (a difference of order h)
        moved = max((x - y).norm() for x, y in zip(pos, start))
        self.assertGreater(moved, 1e-3 * p.diameter * 1e-3)
        self.assertLess(max((x - y).norm() for x, y in zip(pos, free)), 1e-3 * moved)

    def spinning_square(self, steps, rigid):
        # four cubes in a square, spinning about its axis without gravity; the interface between the first two has
        # no fracture energy, so it fails at the first step and leaves a crack inside the fragment
        O.reset()
        a = self.a
        mat = bcm.BondedCellMat(density=1000, Cn=1e6, Ct=1e6, Gfn=1.0, Gft=1.0)
        p = bcm.build_cells([cube(a, (x, y, 0)) for x, y in ((0, 0), (a, 0), (0, a), (a, a))], material=mat)
        self.assertEqual(len(p.interfaces), 4)
        weak = O.interactions[p.cell_ids[0], p.cell_ids[1]]
        weak.phys.Gfn = weak.phys.Gft = 0.0
        spin, centre = Vector3(0, 0, 2e3), Vector3(a, a, 0.5 * a)
        for i in p.cell_ids:
            b = O.bodies[i]
            b.state.angVel = spin
            b.state.vel = spin.cross(b.state.pos - centre)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-12, max_sweeps=100000, rigidIntact=rigid)
        O.dt = 1e-7
        O.trackEnergy = True
        self.initial = bcm.scene.kinetic_energy()
        for _ in range(steps):
            O.step()
        return p, weak, [Vector3(O.bodies[i].state.pos) for i in p.cell_ids]

    def test_a_fragment_with_a_crack_that_carries_nothing_moves_as_one_body(self):
        p, crack, pos = self.spinning_square(10, True)
        self.assertTrue(crack.phys.failed)
        # from the second step on (the first one breaks the weak interface, which no rigid body could)
        self.assertEqual((solver().rigidChecks, solver().rigidRefused, solver().rigidCells), (9, 0, 4))
        self.assertGreater(len(crack.geom.points1), 0)  # its cells touch there
        self.assertEqual(max(r.norm() for r in crack.phys.impulses), 0.0)
        self.assertLess(bcm.scene.energy_budget(self.initial)["closure_error"], 1e-9)
        _, _, free = self.spinning_square(10, False)
        self.assertEqual(solver().rigidChecks, 0)
        # as the full model, to the difference of the position updates (a rigid body turns about its centre)
        moved = max((x - y).norm() for x, y in zip(pos, free))
        travelled = 2e3 * self.a * 10 * 1e-7
        self.assertLess(moved, 1e-3 * travelled)

    def test_cracked_fragments_of_a_plastic_impact_move_as_checked_bodies(self):
        # the plastic reading's laws have no shift, so an impact's fragments qualify, cracks inside them included
        out = bcm.impact.run(ImpactSettings(cells=20, seed=1, velocity=4.0, law="plastic", window=3e-5, max_sweeps=1000),
                             progress=None)
        s = solver()
        self.assertGreater(out["rigid_checks"] - out["rigid_refused"], 100)
        cracks = [I for I in O.interactions if getattr(I.phys, "failed", False)
                  and max(I.id1, I.id2) < len(s.rigidOf) and s.rigidOf[I.id1] >= 0 and s.rigidOf[I.id1] == s.rigidOf[I.id2]]
        self.assertGreater(len(cracks), 0)  # failed interfaces inside a rigid fragment in the last step
        self.assertTrue(all(r.norm() == 0 for I in cracks for r in I.phys.impulses))
        self.assertLess(out["energy_closure_error"], 1e-9)

    def test_a_loaded_scene_checks_its_rigid_fragments(self):
        # rigidOf is saved with the scene, which of its fragments are to be checked is not: they are chosen again
        p = self.particle_on_the_plane()
        for _ in range(5):
            O.step()
        O.saveTmp("checked")
        O.step()
        went_on = [Vector3(O.bodies[i].state.pos) for i in p.cell_ids]
        O.loadTmp("checked")
        checks = solver().rigidChecks
        O.step()
        self.assertEqual(solver().rigidChecks, checks + 1)
        self.assertEqual(solver().rigidCells, len(p.cell_ids))
        self.assertEqual([Vector3(O.bodies[i].state.pos) for i in p.cell_ids], went_on)

    def test_on_by_default(self):
        self.assertTrue(bcm.MoreauJeanSolver().rigidIntact)
        self.assertTrue(ImpactSettings().rigid_intact)
        with self.assertRaisesRegex(TypeError, "rigid_intact = 'yes': expected True or False"):
            ImpactSettings(rigid_intact="yes").checked()

    def test_an_interface_without_fracture_energy_still_fails_at_once(self):
        # G_f = 0: its first decision breaks it, so its fragment must not start as a rigid body
        O.reset()
        p = bcm.build_particle(n_cells=12, seed=5, material=bcm.BondedCellMat(Gfn=0.0))
        O.engines = bcm.scene.engines(gravity=(0, 0, 0))
        O.dt = 1e-7
        O.step()
        self.assertEqual(solver().nFailed, len(p.interfaces))
        self.assertEqual(solver().rigidChecks, 0)


class NewtonSolver(unittest.TestCase):
    """solver='newton' on the closed-form cases, and against NLGS on a bonded particle."""

    def test_resting_block_carries_m_g_h_without_falling_back(self):
        O.reset()
        block = O.bodies[bcm.build_cells([cube(1e-3)], material=bcm.BondedCellMat(density=1000, mu=0.3)).cell_ids[0]]
        plane = bcm.scene.add_plane(0.0, mu=0.4)
        O.engines = bcm.scene.engines(solver="newton", tolerance=1e-10)
        O.dt = 1e-4
        pos0, m = Vector3(block.state.pos), block.state.mass
        for _ in range(50):
            O.step()
            total = sum(r[0] for r in O.interactions[block.id, plane].phys.impulses)
            self.assertAlmostEqual(total / (m * G * O.dt), 1.0, delta=1e-8)
        self.assertLess((block.state.pos - pos0).norm(), 1e-12)
        self.assertEqual(solver().fallbackSteps, 0)
        self.assertGreater(solver().totalNewtonIterations, 0)
        self.assertEqual(solver().totalSweeps, 0)

    def test_drop_without_restitution_stops_on_the_plane(self):
        O.reset()
        block = O.bodies[bcm.build_cells([cube(1e-3)], material=bcm.BondedCellMat(density=1000)).cell_ids[0]]
        bcm.scene.add_plane(0.0, mu=0.4)
        block.state.vel = Vector3(0, 0, -1.0)
        O.engines = bcm.scene.engines(solver="newton", tolerance=1e-10)
        O.dt = 1e-5
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        O.step()
        self.assertLess(abs(block.state.vel[2]), 1e-9)
        budget = bcm.scene.energy_budget(KE0)
        # e = 0: the collision takes exactly the normal kinetic energy (gravity's work included)
        self.assertLess(budget["closure_error"], 1e-12, budget)

    def particle_run(self, name, steps=12):
        O.reset()
        p = bcm.build_particle(n_cells=20, seed=2, orientation="random")
        bcm.scene.place_above_plane(p, gap=0.0, velocity=(0, 0, -6.0))
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(solver=name, tolerance=1e-8, max_sweeps=20000, maxIterations=200)
        O.dt = 2e-7
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        for _ in range(steps):
            O.step()
        state = [tuple(O.bodies[i].state.vel) for i in p.cell_ids]
        return state, bcm.scene.energy_budget(KE0), solver().nFailed

    def test_bonded_particle_agrees_with_nlgs_and_closes_the_budget(self):
        newton, budget, failed = self.particle_run("newton")
        nlgs, _, failed_nlgs = self.particle_run("nlgs")
        self.assertLess(budget["closure_error"], 1e-9, budget)
        self.assertEqual(failed, failed_nlgs)
        worst = max(abs(a - b) for u, w in zip(newton, nlgs) for a, b in zip(u, w))
        self.assertLess(worst, 1e-4 * 6.0)  # both at tol 1e-8, on a chaotic fracture: same to 10^-4 of v
        again, budget2, _ = self.particle_run("newton")
        self.assertEqual(newton, again)  # bit-identical repeats
        self.assertEqual(budget["fracture"], budget2["fracture"])

    def test_invalid_newton_settings_are_rejected_by_name(self):
        s = bcm.MoreauJeanSolver()
        for name, value, text in (("newtonRho", 0.0, "(0, "), ("newtonTestRho", -1.0, "(0, "), ("maxIterations", 0, "[1,"), ("solver", "cg", "'newton' or 'nlgs'")):
            with self.assertRaises(ValueError) as ctx:
                setattr(s, name, value)
            self.assertIn("MoreauJeanSolver." + name, str(ctx.exception))
            self.assertIn(text, str(ctx.exception))


if __name__ == "__main__":
    unittest.main()


class SolverSettings(unittest.TestCase):
    def test_invalid_settings_are_rejected_by_name(self):
        s = bcm.MoreauJeanSolver()
        for name, value, text in (("theta", 0.0, "(0, 1]"), ("theta", 1.5, "(0, 1]"), ("tolerance", -1e-6, "(0, inf)"),
                                  ("maxSweeps", 0, "[1,"), ("relaxation", 2.0, "(0, 2)"), ("warmStartOrder", 3, "[1, 2]"),
                                  ("warmStartOrder", 0, "[1, 2]"), ("domains", 0, "[1,"), ("threads", -1, "[0,"),
                                  ("rigidAfter", -1, "[0,"), ("rigidWakeSpeed", -1.0, "[0, inf)"), ("compressionPasses", -1, "[0, 100]"),
                                  ("compressionPasses", 101, "[0, 100]"), ("velocityFloor", -0.1, "[0, inf)"),
                                  ("flightTolerance", -1e-3, "[0, inf)"), ("newtonAfter", -1, "[0,"), ("newtonMaxBodies", 0, "[1,"),
                                  ("andersonRestart", 0.99, "[1, inf)"), ("impactTolerance", -1e-6, "[0, inf)"), ("impactSteps", -1, "[0,")):
            with self.assertRaises(ValueError) as ctx:
                setattr(s, name, value)
            self.assertIn("MoreauJeanSolver." + name, str(ctx.exception))
            self.assertIn(text, str(ctx.exception))
        for name in ("sweepOrder", "convergence", "sweepFrom"):
            with self.assertRaises(ValueError) as ctx:
                setattr(s, name, "sideways")
            self.assertIn("MoreauJeanSolver." + name, str(ctx.exception))

    def test_non_positive_time_step_stops_the_run_with_a_message(self):
        O.reset()
        bcm.build_cells([cube(1e-3)])
        O.engines = bcm.scene.engines()
        O.dt = 0.0
        with self.assertRaises(Exception) as ctx:
            O.step()
        self.assertIn("O.dt", str(ctx.exception))

    def test_unconverged_steps_are_counted(self):
        O.reset()
        p = bcm.build_particle(n_cells=10, seed=1)
        bcm.scene.place_above_plane(p)
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-12, max_sweeps=2)
        O.dt = 2e-7
        for _ in range(3):
            O.step()
        self.assertGreater(solver().unconvergedSteps, 0)
        self.assertFalse(solver().converged)
        self.assertEqual(solver().sweeps, 2)


class NlgsThenNewton(unittest.TestCase):
    """MoreauJeanSolver.newtonAfter: steps NLGS leaves unsolved after that many sweeps go to Newton from its iterate."""

    def drop(self, **options):
        _, KE0 = drop_particle(30, 1, 6.0, 1e-7, tolerance=1e-6, max_sweeps=400, **options)
        for _ in range(30):
            O.step()
        return bcm.scene.energy_budget(KE0)

    def test_hard_steps_are_solved_by_newton_from_the_nlgs_iterate(self):
        self.drop()
        plain = solver().unconvergedSteps
        self.assertGreater(plain, 0)  # NLGS alone leaves steps at its 400-sweep cap here
        self.assertEqual((solver().newtonTime, solver().newtonUpdates), (0, 0))
        budget = self.drop(newtonAfter=100)
        self.assertGreater(solver().newtonSteps, 0)
        self.assertGreater(solver().newtonSolvedSteps, 0)
        # Newton's share of the solver's time and point updates, booked apart (NLGS's cost per update is the rest's)
        self.assertGreater(solver().newtonTime, 0)
        self.assertLess(solver().newtonTime, solver().solveTime)
        self.assertGreater(solver().newtonUpdates, 0)
        self.assertLess(solver().newtonUpdates, solver().totalUpdates)
        self.assertLess(solver().unconvergedSteps, plain)
        self.assertLess(budget["closure_error"], 1e-9, budget)

    def test_a_cluster_above_newton_max_bodies_stays_with_nlgs(self):
        self.drop(newtonAfter=100, newtonMaxBodies=10)  # 30 cells in one cluster
        self.assertEqual(solver().newtonSteps, 0)


class FlightTolerance(unittest.TestCase):
    """MoreauJeanSolver.flightTolerance: the tolerance of the steps whose problem has no cohesionless point."""

    def run_spinning(self, flight_tolerance, steps=30):
        # an intact 10-cell particle spinning in free flight, solved on its cells (no rigid check): its interfaces
        # carry the cells' centripetal impulses, and nothing else touches
        O.reset()
        p = bcm.build_particle(n_cells=10, seed=1)
        cells = [O.bodies[i] for i in p.cell_ids]
        mass = sum(b.state.mass for b in cells)
        centre = sum((b.state.mass * b.state.pos for b in cells), Vector3.Zero) / mass
        w = Vector3(2e3, -1e3, 3e3)
        for b in cells:
            b.state.angVel = w
            b.state.vel = w.cross(b.state.pos - centre)
        O.engines = bcm.scene.engines(gravity=(0, 0, 0), tolerance=1e-6, max_sweeps=5000, rigidIntact=False, velocityFloor=0.1,
                                      flightTolerance=flight_tolerance)
        O.dt = 2e-7
        O.trackEnergy = True
        KE0 = bcm.scene.kinetic_energy()
        P0 = sum((b.state.mass * b.state.vel for b in cells), Vector3.Zero)
        sweeps = 0
        for _ in range(steps):
            O.step()
            self.assertEqual(solver().nClosed + solver().nOpen, 0)  # nothing touches: every step is in flight
            sweeps += solver().sweeps
        P = sum((b.state.mass * b.state.vel for b in cells), Vector3.Zero)
        return sweeps, P0, P, bcm.scene.energy_budget(KE0)

    def test_steps_in_flight_are_solved_to_the_flight_tolerance(self):
        tight, P0, P, budget = self.run_spinning(0.0)
        loose, P0l, Pl, budgetl = self.run_spinning(1e-3)
        self.assertLess(loose, tight / 2)  # 1e-3 instead of 1e-6: far fewer sweeps
        for b in (budget, budgetl):
            self.assertLess(b["closure_error"], 1e-9, b)
        # the interfaces' impulses are internal: a loose solve still conserves the momentum
        self.assertLess((Pl - P0l).norm(), 1e-12 * P0l.norm() + 1e-18)
        # and the motion differs from the tight solve's within what the tolerance allows
        self.assertAlmostEqual(budgetl["kinetic"] / budget["kinetic"], 1.0, delta=1e-4)

    def test_steps_that_touch_keep_the_tolerance(self):
        def land(flight_tolerance):
            O.reset()
            p = bcm.build_particle(n_cells=10, seed=1)
            bcm.scene.place_above_plane(p, gap=0.0, velocity=(0, 0, -1.0))
            bcm.scene.add_plane(0.0)
            O.engines = bcm.scene.engines(tolerance=1e-6, rigidIntact=False, flightTolerance=flight_tolerance)
            O.dt = 2e-7
            for _ in range(10):
                O.step()
                self.assertGreater(solver().nClosed + solver().nOpen, 0)
            return [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) for i in p.cell_ids]
        self.assertEqual(land(0.0), land(1e-2))  # the same bits: every step has a contact


class FlightSteps(unittest.TestCase):
    """FlightTimeStepper: steps flightSteps × dt long while nothing touches, every contact solved in a step of dt."""
    a, dt, k = 1e-3, 1e-4, 5

    def setUp(self):
        O.reset()
        self.block = O.bodies[bcm.build_cells([cube(self.a, (0, 0, 0.005))], material=bcm.BondedCellMat(density=1000, mu=0.3)).cell_ids[0]]
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-12, flight_steps=self.k)
        O.dt = self.dt
        O.trackEnergy = True

    def test_a_falling_block_flies_in_long_steps_and_lands_in_a_step_of_dt(self):
        z0, t, landed = self.block.state.pos[2], 0.0, False
        for _ in range(200):
            O.step()
            t += O.dt
            touching = solver().nClosed + solver().nOpen > 0
            if touching:
                self.assertEqual(O.dt, self.dt)  # a contact's step is the collision duration, whatever was planned
                landed = True
            elif not landed:  # free fall: the θ-method is exact under constant gravity, in steps of any length
                self.assertAlmostEqual(self.block.state.pos[2], z0 - 0.5 * G * t * t, delta=1e-12)
        self.assertTrue(landed)
        self.assertGreater(solver().longSteps, 10)
        self.assertGreaterEqual(solver().shortenedSteps, 1)  # the landing was planned long
        self.assertAlmostEqual(self.block.state.vel[2], 0.0, delta=1e-9)  # e = 0: at rest on the plane
        # θ-method: penetration <= (1-θ) h |u_n| at impact, with h = dt (a long step would allow flightSteps times that)
        v_impact = math.sqrt(2 * G * (z0 - 0.5 * self.a))
        self.assertLessEqual(solver().maxPenetration, 0.5 * self.dt * (v_impact + G * self.dt) * (1 + 1e-9))
        self.assertLess(bcm.scene.energy_budget(0.0)["closure_error"], 1e-9)

    def test_a_long_step_above_flight_sweeps_ends_the_flight_until_a_step_touches(self):
        # a bonded pair solved on its cells (no rigid check): every step's NLGS sweeps its interface's points
        O.reset()
        bcm.build_cells([cube(self.a, (0, 0, 0.005)), cube(self.a, (self.a, 0, 0.005))], material=bcm.BondedCellMat(density=1000))
        bcm.scene.add_plane(0.0)
        O.engines = bcm.scene.engines(tolerance=1e-12, flight_steps=self.k, rigidIntact=False)
        O.dt = self.dt
        stepper = O.engines[0]
        self.assertEqual(stepper.flightSweeps, 100)
        for _ in range(5):  # the first step touches (true before any step), the next ones fly within 100 sweeps
            O.step()
        self.assertEqual(O.dt, self.k * self.dt)
        self.assertTrue(stepper.flightArmed)
        self.assertGreater(solver().sweeps, 0)
        stepper.flightSweeps = 0  # the last long step is above it: the next step is judged on it
        O.step()
        self.assertEqual(O.dt, self.dt)
        self.assertTrue(stepper.flightEnded)
        self.assertEqual(stepper.flightsEnded, 1)
        steps = 0
        while solver().nClosed + solver().nOpen == 0:
            O.step()
            self.assertEqual(O.dt, self.dt)  # until the pair lands
            steps += 1
            self.assertLess(steps, 400)
        O.step()  # the stepper reads the landing step at the start of the next one
        self.assertFalse(stepper.flightEnded)
        self.assertFalse(stepper.flightArmed)
        self.assertEqual(stepper.flightsEnded, 1)

    def test_a_step_of_one_dt_is_the_plain_solver(self):
        O.engines = bcm.scene.engines(tolerance=1e-12)  # flight_steps 1: no stepper
        self.assertFalse(any(isinstance(e, bcm.FlightTimeStepper) for e in O.engines))
        for _ in range(20):
            O.step()
            self.assertEqual(O.dt, self.dt)
        self.assertEqual(solver().longSteps, 0)

    def test_invalid_settings_are_rejected_by_name(self):
        O.engines[0].flightSteps = 0
        with self.assertRaisesRegex(Exception, "flightSteps"):
            O.step()
        O.engines[0].flightSteps, O.engines[0].flightSweeps = 2, -1
        with self.assertRaisesRegex(Exception, "flightSweeps"):
            O.step()
        O.engines = [bcm.FlightTimeStepper()] + O.engines[1:-1]  # no solver
        with self.assertRaisesRegex(Exception, "no MoreauJeanSolver"):
            O.step()
        with self.assertRaisesRegex(ValueError, "flight_steps"):
            ImpactSettings(flight_steps=0).checked()
        with self.assertRaisesRegex(ValueError, "flight_steps"):
            bcm.scene.engines(flight_steps=0)
        with self.assertRaisesRegex(ValueError, "flight_sweeps"):
            ImpactSettings(flight_sweeps=-1).checked()
        with self.assertRaisesRegex(ValueError, "flight_sweeps"):
            bcm.scene.engines(flight_steps=2, flight_sweeps=-1)


class IndependentParts(unittest.TestCase):
    """MoreauJeanSolver.independentParts: a scene's parts that share no moving body solved one after the other."""

    def run_scene(self, with_second, steps=40, **options):
        """Particle A (12 cells) dropped on the plane, alone or beside particle B (20 cells, 4 mm away, faster): A's cells'
        states after `steps` steps, and the largest nParts seen."""
        O.reset()
        a = bcm.build_particle(n_cells=12, seed=2, orientation="random")
        bcm.scene.place_above_plane(a, gap=1e-6, velocity=(0, 0, -5.0))
        if with_second:
            b = bcm.build_particle(n_cells=20, seed=5, orientation="random", center=(4e-3, 0, 0))
            bcm.scene.place_above_plane(b, gap=1e-6, velocity=(0, 0, -8.0))
        bcm.scene.add_plane(0.0)
        # an explicit velocity floor: the engine's default (1e-9 of the fastest body) would make the scene's measure
        # depend on B
        O.engines = bcm.scene.engines(tolerance=1e-5, max_sweeps=3000, velocityFloor=0.5, **options)
        O.dt = 2e-7
        parts = 0
        for _ in range(steps):
            O.step()
            parts = max(parts, solver().nParts)
        return [tuple(O.bodies[i].state.pos) + tuple(O.bodies[i].state.vel) + tuple(O.bodies[i].state.angVel) for i in a.cell_ids], parts

    def test_a_particle_moves_beside_another_as_it_moves_alone(self):
        alone, parts_alone = self.run_scene(False)
        beside, parts_beside = self.run_scene(True)
        self.assertEqual(parts_alone, 1)
        self.assertEqual(parts_beside, 2)
        self.assertEqual(alone, beside)  # to the bit
        # solved as one problem, A's steps stop when the two particles' summed measure does: another trajectory
        together, parts = self.run_scene(True, independentParts=False)
        self.assertEqual(parts, 1)
        self.assertNotEqual(alone, together)

    def test_parts_of_comparable_size_are_solved_side_by_side_not_in_slabs(self):
        # on 4 domains, A beside B is two parts, the larger with less than 3/4 of the points (slabsShare): each part is
        # solved on one domain, so A moves as alone on one domain, to the bit (only the steps where B alone touches, one
        # part, go in slabs); every step in slabs (slabsShare = 0) moves it otherwise, and A alone on 4 domains (one
        # part) is solved in slabs
        alone, _ = self.run_scene(False)
        side_by_side, parts = self.run_scene(True, domains=4, threads=2)
        self.assertEqual(parts, 2)
        self.assertEqual(alone, side_by_side)
        some = solver().slabSteps
        slabs, _ = self.run_scene(True, domains=4, threads=2, slabsShare=0.0)
        self.assertGreater(solver().slabSteps, some + 10)
        self.assertNotEqual(alone, slabs)
        self.run_scene(False, domains=4, threads=2)
        self.assertGreater(solver().slabSteps, 0)
        with self.assertRaises(ValueError) as e:
            self.run_scene(False, slabsShare=1.5)
        self.assertIn("MoreauJeanSolver.slabsShare", str(e.exception))

    def test_parts_solved_side_by_side_move_as_one_after_the_other(self):
        one, _ = self.run_scene(True, threads=1)
        two, parts = self.run_scene(True, threads=2)
        self.assertEqual(parts, 2)
        self.assertEqual(one, two)  # to the bit
