"""The impact driver: outputs and their definitions, damage against speed, sweeps that resume, and the
regression check against data/reference_impacts.jsonl."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

from yade import O

from bcm.impact import ImpactSettings, TIMING_KEYS, collision_duration, run, yade_threads
from bcmpost.quantities import failure_difference, in_surface_convention, validity
from bcmpost.regression import (errors_against, inputs_of, load_reference, meets_criterion, mismatches, off_range, same_impact,
                                tight_reference_of, tight_references_of)
from test_bad_input import impact as impact_script

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPTS = os.path.join(REPO, "scripts")
REQUIRED = ("W_k_minus", "W_k_plus", "W_f", "W_c", "W_stored", "W_friction", "W_collision", "s_total", "s_failed", "D_w",
            "eta", "omega", "e_k2", "chi", "N_cells", "N_interfaces", "N_failed", "N_f", "fragment_masses",
            "largest_fragment_fraction", "dt", "steps", "sweeps_total", "simulated_time", "wall_time_s",
            "energy_closure_error", "end_criterion", "unconverged_steps", "ell_n", "ell_t", "cell_size",
            "ell_over_cell_size", "validity_warning", "failed_interfaces", "peak_work_intact", "marginal_interfaces",
            "D_w_marginal") + TIMING_KEYS
SMALL = dict(cells=12, window=2e-5)

_cache = {}


def small_impact(velocity, seed=0):
    key = (velocity, seed)
    if key not in _cache:
        _cache[key] = run(ImpactSettings(velocity=velocity, seed=seed, **SMALL), progress=None)
    return _cache[key]


class Outputs(unittest.TestCase):
    def test_every_output_is_there_and_follows_its_definition(self):
        r = small_impact(6.0)
        for key in REQUIRED + tuple(ImpactSettings.__dataclass_fields__):
            self.assertIn(key, r)
        json.dumps(r, allow_nan=False)  # no NaN or inf
        self.assertAlmostEqual(r["W_k_minus"], 0.5 * r["mass"] * 6.0 ** 2, delta=1e-15 * r["W_k_minus"])
        self.assertAlmostEqual(r["eta"], r["D_w"] / r["omega"], delta=1e-12 * r["eta"])  # one G_f: η = D_w/ω
        self.assertAlmostEqual(r["D_w"], r["s_failed"] / r["s_total"], delta=1e-15)
        self.assertAlmostEqual(r["e_k2"], r["W_k_plus"] / r["W_k_minus"], delta=1e-15)
        self.assertAlmostEqual(r["chi"], r["W_k_plus"] / r["W_f"], delta=1e-12 * r["chi"])
        self.assertAlmostEqual(r["W_c"], r["W_k_minus"] - r["W_k_plus"] - r["W_f"], delta=1e-15 * r["W_k_minus"])
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertEqual(r["end_criterion"], "quiet")
        self.assertAlmostEqual(sum(r["fragment_masses"]), r["mass"], delta=1e-12 * r["mass"])
        self.assertEqual(len(r["fragment_masses"]), r["N_f"])
        self.assertEqual(r["dt"], collision_duration(1e-3, 2500, 70e9))
        self.assertAlmostEqual(r["simulated_time"], r["steps"] * r["dt"], delta=1e-15)
        # the solver's phases are parts of its time
        parts = [r[k] for k in ("time_solve_proper_s", "time_setup_s", "time_laws_s")]
        self.assertTrue(all(t > 0 for t in parts), parts)
        self.assertLessEqual(sum(parts), r["time_solver_s"])
        self.assertLessEqual(r["time_newton_s"], r["time_solve_proper_s"])
        self.assertLessEqual(r["newton_updates_total"], r["point_updates_total"])

    def test_the_plastic_reading_dissipates_instead_of_storing_and_closes_the_budget(self):
        r = run(ImpactSettings(velocity=10.0, seed=2, law="plastic", **SMALL), progress=None)
        self.assertEqual(r["law"], "plastic")
        self.assertGreater(r["D_w"], 0)
        self.assertEqual(r["W_stored"], 0.0)
        self.assertGreaterEqual(r["W_plastic"], -1e-12 * r["W_k_minus"])  # each step's plastic work is >= 0; what failed interfaces hand to fracture is subtracted again: 0 to round-off
        self.assertGreater(r["W_fracture_stored"], 0.0)  # failed interfaces: all the work they dissipated
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertEqual(small_impact(10.0, seed=2)["W_plastic"], 0.0)  # the reversible default has none

    def test_the_residual_measure_reaches_the_solver_and_closes_the_budget(self):
        r = run(ImpactSettings(velocity=6.0, convergence="residual", **SMALL), progress=None)
        self.assertEqual(O.engines[-1].convergence, "residual")
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertEqual(r["end_criterion"], "quiet")
        self.assertNotEqual(r["sweeps_total"], small_impact(6.0)["sweeps_total"])  # another stopping rule, not the default's

    def test_newton_takes_over_unsolved_steps_with_up_to_100_iterations(self):
        run(ImpactSettings(velocity=6.0, end_time=1e-6, **SMALL), progress=None)
        solver = O.engines[-1]
        self.assertEqual((solver.newtonAfter, solver.maxIterations), (1000, 100))
        run(ImpactSettings(velocity=6.0, max_iterations=7, end_time=1e-6, **SMALL), progress=None)
        self.assertEqual(O.engines[-1].maxIterations, 7)

    def test_compression_passes_reach_the_solver_and_close_the_budget(self):
        r = run(ImpactSettings(velocity=6.0, compression_passes=1, **SMALL), progress=None)
        self.assertEqual(O.engines[-1].compressionPasses, 1)
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertEqual(r["end_criterion"], "quiet")
        self.assertNotEqual(r["sweeps_total"], small_impact(6.0)["sweeps_total"])  # another iteration than the default's

    def test_the_anderson_restart_factor_reaches_the_engine(self):
        r = run(ImpactSettings(velocity=6.0, anderson_restart=1.0, **SMALL), progress=None)
        self.assertEqual(O.engines[-1].andersonRestart, 1.0)
        self.assertEqual(r["anderson_restart"], 1.0)
        self.assertLess(r["energy_closure_error"], 1e-9)
        self.assertEqual(small_impact(6.0)["anderson_restart"], 1.02)
        with self.assertRaises(ValueError) as ctx:
            ImpactSettings(anderson_restart=0.5).checked()
        self.assertIn("anderson_restart", str(ctx.exception))

    def test_the_velocity_floor_follows_the_impact_velocity_and_can_be_set(self):
        r = small_impact(6.0)
        self.assertEqual(r["velocity_floor"], 0.1 * 6.0)
        # over the impact's first 11 steps (whole impacts take other paths, whose sweeps differ by more than this), all
        # solved to tol
        default = run(ImpactSettings(velocity=6.0, end_time=2e-6, impact_tol=1e-4, **SMALL), progress=None)
        loose = run(ImpactSettings(velocity=6.0, velocity_floor=3.0, end_time=2e-6, impact_tol=1e-4, **SMALL), progress=None)
        self.assertEqual(O.engines[-1].velocityFloor, 3.0)
        self.assertLess(loose["energy_closure_error"], 1e-9)
        self.assertLess(loose["sweeps_total"], 0.8 * default["sweeps_total"])  # solved to tol times a larger velocity
        with self.assertRaises(ValueError) as ctx:
            ImpactSettings(velocity_floor=-1.0).checked()
        self.assertIn("velocity_floor", str(ctx.exception))

    def test_a_particle_that_leaves_the_plane_flies_in_long_steps_to_the_same_outcome(self):
        # the regression set's rebound, flying through its quiet window (the end in flight would stop both runs at once)
        case = dict(cells=20, seed=0, velocity=0.5, window=3e-5, max_sweeps=1000, flight_end=False)
        every = run(ImpactSettings(**case), progress=None)  # the default: every step dt
        self.assertEqual(every["flight_steps"], 1)
        self.assertEqual(len(O.engines), 4)  # no stepper
        flying = run(ImpactSettings(flight_steps=10, **case), progress=None)
        self.assertEqual(flying["flight_steps"], 10)
        self.assertEqual(O.engines[0].flightSteps, 10)
        self.assertEqual(every["flight_steps_taken"], 0)
        self.assertGreater(flying["flight_steps_taken"], 0)
        self.assertLess(flying["steps"], every["steps"] / 2)
        # the window is a time: the quiet end comes at most one long step apart
        self.assertLessEqual(abs(flying["simulated_time"] - every["simulated_time"]), 10 * every["dt"])
        for key in ("D_w", "N_f", "N_failed"):
            self.assertEqual(flying[key], every[key], key)
        self.assertAlmostEqual(flying["e_k2"] / every["e_k2"], 1.0, delta=0.03)
        self.assertLess(flying["energy_closure_error"], 1e-9)
        # a fixed end time is reached exactly: the last steps are dt again
        fixed = run(ImpactSettings(end_time=2e-5, flight_steps=10, **case), progress=None)
        self.assertGreater(fixed["flight_steps_taken"], 0)
        self.assertAlmostEqual(fixed["simulated_time"], round(2e-5 / fixed["dt"]) * fixed["dt"], delta=1e-6 * fixed["dt"])
        self.assertEqual(fixed["end_criterion"], "fixed time")

    def test_hard_steps_are_written_for_replay(self):
        with tempfile.TemporaryDirectory() as d:
            folder = os.path.join(d, "steps")
            r = run(ImpactSettings(velocity=6.0, end_time=4e-6, **SMALL), progress=None, dump_dir=folder, dump_above=50)
            self.assertEqual(O.engines[-1].dumpSweepsAbove, 50)
            written = os.listdir(folder)
            self.assertTrue(written)
            self.assertTrue(all(name.startswith("step.") for name in written), written)
            self.assertLess(len(written), r["steps"] + 1)
            with self.assertRaises(TypeError):
                run(ImpactSettings(velocity=6.0, end_time=4e-7, **SMALL), progress=None, dump_dir=folder, dump_above=1.5)
            # replayed without YADE: points updated in pairs or one at a time, the same bits; a bad value is named
            tool = os.path.join(os.environ.get("BCM_BUILD_DIR", os.path.join(REPO, "build")), "bcm_solve_problem")
            step = os.path.join(folder, sorted(written)[0])
            replays = [subprocess.run([tool, step, "paired=%d" % k], capture_output=True, text=True) for k in (0, 1)]
            for p in replays:
                self.assertEqual(p.returncode, 0, p.stderr)
            one, two = (json.loads(p.stdout) for p in replays)
            self.assertGreater(one["sweeps"], 0)
            self.assertEqual((one["sweeps"], one["residual"], one["solution"]), (two["sweeps"], two["residual"], two["solution"]))
            # the fingerprint tells solutions apart; history=1 adds the measure after each sweep
            other = json.loads(subprocess.run([tool, step, "tolerance=1e-2"], capture_output=True, text=True).stdout)
            self.assertTrue(other["sweeps"] < one["sweeps"] and other["solution"] != one["solution"])
            lines = subprocess.run([tool, step, "history=1"], capture_output=True, text=True).stdout.splitlines()
            history = json.loads(lines[1])
            self.assertEqual(len(history["history"]), one["sweeps"])
            self.assertEqual(len(history["law_history"]), one["sweeps"])
            # the step stopped on the last sweep's measure or on its laws' residual, whichever is the residual reported
            last = (history["history"][-1], history["law_history"][-1])
            self.assertTrue(any(abs(x - one["residual"]) <= 1e-3 * one["residual"] for x in last), (last, one["residual"]))
            bad = subprocess.run([tool, step, "maxSweeps=12x"], capture_output=True, text=True)
            self.assertEqual(bad.returncode, 1)
            self.assertIn("maxSweeps=12x: not an integer", bad.stderr)

    def test_both_surface_conventions_are_reported(self):
        r = small_impact(10.0, seed=2)
        self.assertGreater(r["D_w"], 0)
        self.assertAlmostEqual(r["eta_faces"], 2 * r["eta"], delta=1e-15 * r["eta"])
        self.assertAlmostEqual(r["omega_faces"], r["omega"] / 2, delta=1e-15 * r["omega"])
        self.assertAlmostEqual(r["W_c_faces"], r["W_k_minus"] - r["W_k_plus"] - 2 * r["W_f"], delta=1e-15 * r["W_k_minus"])
        faces = in_surface_convention(r, "faces")
        self.assertEqual((faces["D_w"], faces["e_k2"]), (r["D_w"], r["e_k2"]))  # conventions do not change these
        self.assertEqual(faces["eta"], r["eta_faces"])
        self.assertEqual(in_surface_convention(r, "interfaces")["eta"], r["eta"])
        with self.assertRaises(ValueError) as e:
            in_surface_convention(r, "cells")
        self.assertIn("surface", str(e.exception))

    def test_the_validity_check_flags_interfaces_that_open_by_a_cell_size(self):
        r = small_impact(6.0)
        self.assertFalse(r["validity_warning"])
        self.assertLess(r["ell_over_cell_size"], 0.015)  # the paper's range: 1 µm against ~0.2 mm cells
        self.assertAlmostEqual(r["ell_n"], r["Gfn"] / r["Cn"], delta=1e-18)
        # weak interfaces (C = 10 kPa, l = 0.1 mm) of 50 cells: l ~ d_c / 2, warned on stderr and in the JSON
        out = subprocess.run([os.path.join(SCRIPTS, "yade-bcm"), "-n", "-x", os.path.join(SCRIPTS, "impact.py"), "--cells", "50",
                              "--Cn", "1e4", "--Ct", "1e4", "--end-time", "2e-7"], capture_output=True, text=True)
        self.assertEqual(out.returncode, 0, out.stderr[-2000:])
        weak = json.loads(out.stdout.strip().splitlines()[-1])
        self.assertTrue(weak["validity_warning"])
        self.assertGreater(weak["ell_over_cell_size"], 0.3)
        self.assertIn("outside the model's validity", out.stderr)
        self.assertIsNone(validity(0.0, 1e6, 1.0, 1.0, 1e-9, 10)["ell_over_cell_size"])  # no strength: l infinite
        self.assertTrue(validity(0.0, 1e6, 1.0, 1.0, 1e-9, 10)["validity_warning"])

    def test_failed_interfaces_and_the_marginal_ones_are_listed(self):
        r = small_impact(6.0, seed=1)
        failed = r["failed_interfaces"]
        self.assertEqual(len(failed), r["N_failed"])
        self.assertEqual(len({k for k, _, _ in failed}), len(failed))
        for k, step, mode in failed:
            self.assertTrue(0 <= k < r["N_interfaces"] and 1 <= step <= r["steps"] and mode in (1, 2))
        self.assertTrue(0 <= r["peak_work_intact"] < 1)
        for k, peak in r["marginal_interfaces"]:
            self.assertTrue(0.95 <= peak <= r["peak_work_intact"])
            self.assertNotIn(k, [f[0] for f in failed])
        self.assertEqual(r["D_w_marginal"] > 0, len(r["marginal_interfaces"]) > 0)
        self.assertLessEqual(r["D_w"] + r["D_w_marginal"], 1.0)
        # the same particle hit harder: the interfaces failed in one run only account for the difference in count
        harder = small_impact(10.0, seed=1)
        only_harder, only_softer = failure_difference(harder, r)
        self.assertEqual(len(only_harder) - len(only_softer), harder["N_failed"] - r["N_failed"])
        self.assertGreater(len(only_harder), 0)
        self.assertEqual(failure_difference(r, r), ([], []))

    def test_damage_grows_with_the_impact_speed_from_zero(self):
        damage = [small_impact(v, seed=1)["D_w"] for v in (0.5, 4.0, 10.0)]
        self.assertEqual(damage[0], 0.0)
        self.assertLess(damage[0], damage[1])
        self.assertLess(damage[1], damage[2])

    def test_the_end_guard_waits_for_a_collision_the_quiet_window_would_miss(self):
        # 20 cells at 10 m/s: quiet over 30 µs at step 640 while a fragment is still on its way to another; the guard
        # (on by default) predicts it and the run goes on past that collision (the same failures, less kinetic energy left)
        self.assertTrue(ImpactSettings().end_guard)
        case = dict(cells=20, seed=2, velocity=10.0, window=3e-5, max_sweeps=1000)
        plain, guarded = run(ImpactSettings(end_guard=False, **case), progress=None), run(ImpactSettings(**case), progress=None)
        self.assertEqual(plain["end_guard_holds"], 0)
        self.assertGreaterEqual(guarded["end_guard_holds"], 1)
        self.assertGreater(guarded["steps"], plain["steps"])
        self.assertEqual(guarded["end_criterion"], "quiet")
        self.assertEqual(guarded["D_w"], plain["D_w"])
        self.assertLess(guarded["e_k2"], plain["e_k2"])
        self.assertLess(guarded["energy_closure_error"], 1e-9)
        with self.assertRaises(TypeError):
            ImpactSettings(end_guard="yes").checked()

    def test_slow_fragments_whose_contacts_cannot_matter_do_not_hold_the_end(self):
        # 20 cells at 10 m/s, seed 0: every predicted contact holds the run 7 times (1,249 steps); with the slowest
        # fragments that carry 5 % of W_k- together left out of the look-ahead, once (781 steps): what the run no longer
        # waits for can take at most that much from the motion
        self.assertEqual(ImpactSettings().guard_energy, ImpactSettings().quiet)
        case = dict(cells=20, seed=0, velocity=10.0, window=3e-5, max_sweeps=1000)
        every, some = run(ImpactSettings(guard_energy=0.0, **case), progress=None), run(ImpactSettings(guard_energy=0.05, **case), progress=None)
        self.assertLess(some["end_guard_holds"], every["end_guard_holds"])
        self.assertLess(some["steps"], every["steps"])
        self.assertEqual((some["D_w"], some["N_f"]), (every["D_w"], every["N_f"]))
        self.assertLess(abs(some["e_k2"] - every["e_k2"]), 0.05)
        self.assertEqual(some["guard_energy"], 0.05)

    def test_a_particle_in_free_flight_has_ended_its_impact(self):
        # 20 cells at 0.5 m/s bounce off intact: with the flight end (the default) the run stops 20 steps after the last
        # step that touched anything (33 steps); with the quiet window alone (30 µs here) 161 steps, the same outcome
        self.assertTrue(ImpactSettings().flight_end)
        case = dict(cells=20, seed=0, velocity=0.5)
        flight, windowed = run(ImpactSettings(**case), progress=None), run(ImpactSettings(flight_end=False, window=3e-5, **case), progress=None)
        self.assertEqual(flight["end_criterion"], "flight")
        self.assertEqual(windowed["end_criterion"], "quiet")
        self.assertFalse(O.engines[-1].fragmentsTouch)  # the windowed run's last step: nothing touched the flying particle
        self.assertLess(flight["steps"], windowed["steps"] / 2)
        self.assertEqual((flight["D_w"], flight["N_f"]), (windowed["D_w"], windowed["N_f"]))
        self.assertAlmostEqual(flight["e_k2"], windowed["e_k2"], delta=0.01 * windowed["e_k2"])
        self.assertLess(flight["energy_closure_error"], 1e-9)
        with self.assertRaises(TypeError):
            ImpactSettings(flight_end="yes").checked()

    def test_a_crack_inside_a_flying_fragment_does_not_hold_its_end(self):
        # 20 cells at 1 m/s, seed 0: two interfaces fail, the particle stays one fragment and flies off with the faces of
        # its cracks touching: a contact inside the fragment (touching), not between fragments (fragmentsTouch)
        r = run(ImpactSettings(cells=20, seed=0, velocity=1.0), progress=None)
        self.assertEqual(r["end_criterion"], "flight")
        self.assertGreaterEqual(r["N_failed"], 1)
        self.assertEqual(r["N_f"], 1)
        self.assertTrue(O.engines[-1].touching)
        self.assertFalse(O.engines[-1].fragmentsTouch)

    def test_what_a_flying_fragment_takes_from_its_own_motion_is_counted_apart(self):
        # 20 cells at 1 m/s, seed 1, through a 30 µs window: the bounced particle's self-stressed interfaces take ~1e-3
        # W_k- from its motion in flight, booked as collisions and stored energy like any other and counted apart too
        r = run(ImpactSettings(cells=20, seed=1, velocity=1.0, flight_end=False, window=3e-5), progress=None)
        free = O.engines[-1].freeFragmentExchange
        self.assertGreater(free, 1e-4 * r["W_k_minus"])
        self.assertLess(free, O.energy["collisionCells"] + O.energy["interfaceStored"])

    def test_a_flight_ends_only_once_no_contact_is_predicted(self):
        # 20 cells at 1 m/s, seed 1: the particle leaves the plane tumbling and meets it again; the look-ahead sees that
        # coming and the run goes on through it before it ends in flight
        r = run(ImpactSettings(cells=20, seed=1, velocity=1.0), progress=None)
        self.assertEqual(r["end_criterion"], "flight")
        self.assertGreaterEqual(r["end_guard_holds"], 1)
        self.assertLess(r["energy_closure_error"], 1e-9)

    def test_the_impacts_first_steps_can_be_solved_tighter_without_counting_as_unconverged(self):
        default = run(ImpactSettings(velocity=6.0, end_time=2e-6, impact_tol=1e-4, **SMALL), progress=None)
        self.assertEqual((default["impact_tol"], default["impact_steps_short"]), (default["tol"], 0))
        # the defaults: the first 10 steps at 3e-6, or at tol if that is tighter
        self.assertEqual((ImpactSettings().checked().impact_tol, ImpactSettings().checked().impact_steps), (3e-6, 10))
        self.assertEqual(ImpactSettings(tol=1e-6).checked().impact_tol, 1e-6)
        # 1e-9 is out of reach in 300 sweeps: those steps end between it and tol
        tight = run(ImpactSettings(velocity=6.0, end_time=2e-6, impact_tol=1e-9, impact_steps=4, max_sweeps=300, **SMALL), progress=None)
        solver = O.engines[-1]
        self.assertEqual(solver.tolerance, 1e-4)  # the engine's own tolerance; its first four steps at impactTolerance
        self.assertEqual((solver.impactTolerance, solver.impactSteps), (1e-9, 4))
        self.assertGreater(tight["sweeps_total"], default["sweeps_total"])
        self.assertGreaterEqual(tight["impact_steps_short"], 1)
        self.assertLessEqual(tight["impact_steps_short"], 4)
        self.assertEqual(tight["unconverged_steps"], solver.unconvergedSteps - tight["impact_steps_short"])
        self.assertLess(tight["energy_closure_error"], 1e-9)
        for kwargs in (dict(impact_tol=1e-3), dict(impact_tol=0.0), dict(impact_steps=-1)):
            with self.assertRaises(ValueError) as e:
                ImpactSettings(**kwargs).checked()
            self.assertTrue(str(e.exception).startswith(next(iter(kwargs)) + " "), str(e.exception))

    def test_domains_default_to_four_on_two_threads_and_one_on_one(self):
        # YADE's own threads (yade -jN; scripts/test runs without -j: one)
        self.assertEqual(ImpactSettings().checked().domains, 4 if yade_threads() >= 2 else 1)
        self.assertEqual(ImpactSettings(threads=1).checked().domains, 1)
        self.assertEqual(ImpactSettings(threads=2).checked().domains, 4)
        self.assertEqual(ImpactSettings(threads=2, domains=2).checked().domains, 2)
        self.assertEqual(ImpactSettings().checked().slabs_share, 0.75)
        for bad in (-0.1, 1.5):
            with self.assertRaises(ValueError) as e:
                ImpactSettings(slabs_share=bad).checked()
            self.assertTrue(str(e.exception).startswith("slabs_share "), str(e.exception))
        with self.assertRaises(ValueError) as e:
            ImpactSettings(domains=0).checked()
        self.assertTrue(str(e.exception).startswith("domains "), str(e.exception))

    def test_tightened_first_steps_are_solved_on_one_domain(self):
        dt = ImpactSettings(**SMALL).checked().dt
        def first(steps, domains):
            return run(ImpactSettings(velocity=6.0, end_time=steps * dt, impact_steps=2, domains=domains, threads=1, **SMALL),
                       progress=None)
        one, four = first(2, 1), first(2, 4)
        self.assertEqual(four["steps"], 2)
        self.assertEqual((four["sweeps_total"], four["W_k_plus"]), (one["sweeps_total"], one["W_k_plus"]))
        later_one, later_four = first(4, 1), first(4, 4)
        self.assertEqual(O.engines[-1].domains, 4)  # the steps after them on the run's domains
        self.assertNotEqual(later_four["sweeps_total"], later_one["sweeps_total"])
        self.assertLess(later_four["energy_closure_error"], 1e-9)
        # the tightened steps and one domain take no slab step; the particle's two later steps (one part) go in slabs
        self.assertEqual((one["slab_steps"], four["slab_steps"], later_one["slab_steps"], later_four["slab_steps"]), (0, 0, 0, 2))

    def test_bad_settings_name_the_parameter(self):
        for kwargs, name in ((dict(velocity=-1), "velocity"), (dict(velocity=0.05), "velocity"), (dict(en=1.5), "en"),
                             (dict(dt=0.0), "dt"), (dict(cells=0), "cells"), (dict(Cn=float("nan")), "Cn"),
                             (dict(convergence="energy"), "convergence"), (dict(compression_passes=-1), "compression_passes"),
                             (dict(guard_energy=-1e-3), "guard_energy"), (dict(guard_energy=2.0), "guard_energy"),
                             (dict(newton_test_rho=0.0), "newton_test_rho")):
            with self.assertRaises(ValueError) as e:
                ImpactSettings(**kwargs).checked()
            self.assertTrue(str(e.exception).startswith(name + " "), str(e.exception))


class Script(unittest.TestCase):
    def test_command_line_writes_the_json_and_the_plot(self):
        with tempfile.TemporaryDirectory() as d:
            out, png = os.path.join(d, "r.json"), os.path.join(d, "r.png")
            p = impact_script("--cells", "8", "--velocity", "5", "--window", "1e-5", "--out", out, "--plot", png)
            self.assertEqual(p.returncode, 0, p.stderr[-1500:])
            with open(out) as f:
                r = json.load(f)
            self.assertEqual((r["cells"], r["velocity"]), (8, 5.0))
            self.assertGreater(len(r["history"]["t"]), 2)
            self.assertGreater(os.path.getsize(png), 10000)

    def test_bad_options_are_reported_before_the_run(self):
        p = impact_script("--max-sweeps", "0")
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("--max-sweeps", p.stderr)
        p = impact_script("--impact-tol", "1e-3")  # looser than --tol
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("--impact-tol", p.stderr)
        p = impact_script("--out", "/nonexistent/folder/r.json")
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("cannot write", p.stderr)


class Sweep(unittest.TestCase):
    def test_an_interrupted_sweep_resumes_without_losing_or_repeating_runs(self):
        with tempfile.TemporaryDirectory() as d:
            results = os.path.join(d, "runs.jsonl")
            cmd = ["/usr/bin/python3", os.path.join(SCRIPTS, "sweep.py"), results, "--velocity", "3", "6", "--cells", "6",
                   "--seeds", "0", "--jobs", "2", "--", "--window", "1e-5"]
            # first sweep: one run only, then a line cut short, as an interruption during a write leaves it
            first = subprocess.run(cmd[:4] + ["3"] + cmd[6:], capture_output=True, text=True)
            self.assertEqual(first.returncode, 0, first.stderr[-1500:])
            with open(results, "a") as f:
                f.write('{"velocity": 6.0, "D_w"')
            again = subprocess.run(cmd, capture_output=True, text=True)
            self.assertEqual(again.returncode, 0, again.stderr[-1500:])
            self.assertIn("1 already in", again.stderr)
            with open(results) as f:
                runs = [json.loads(line) for line in f]
            self.assertEqual(sorted(r["velocity"] for r in runs), [3.0, 6.0])
            third = subprocess.run(cmd, capture_output=True, text=True)
            self.assertIn("0 to do", third.stderr)


class Figures(unittest.TestCase):
    def test_plot_fits_omega_star_and_writes_every_figure_with_its_numbers(self):
        import random
        from bcmpost.fits import damage_form
        rng = random.Random(1)
        with tempfile.TemporaryDirectory() as d:
            results = os.path.join(d, "runs.jsonl")
            with open(results, "w") as f:
                for v in (1.0, 2.0, 4.0, 8.0):
                    for Gf in (0.5, 1.0):
                        for seed in range(3):
                            omega = v * v / Gf * (1 + 0.05 * rng.random())
                            Dw = float(damage_form(omega, 2.0)) * (1 + 0.02 * (rng.random() - 0.5))
                            f.write(json.dumps(dict(velocity=v, Gfn=Gf, Gft=Gf, Cn=1e6, Ct=1e6, mu=0.4, cells=100, seed=seed,
                                                    omega=omega, D_w=Dw, eta=Dw / omega, e_k2=0.1, chi=0.5, N_f=3,
                                                    normalised_stress=0.2)) + "\n")
            p = subprocess.run(["/usr/bin/python3", os.path.join(SCRIPTS, "plot.py"), results, "--out", d], capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            for name in ("Dw_eta_vs_velocity_D_w", "Dw_eta_vs_omega_D_w", "Dw_eta_vs_omega_eta", "ek2_chi_vs_omega_chi"):
                self.assertTrue(os.path.exists(os.path.join(d, name + ".png")), name)
            self.assertTrue(os.path.exists(os.path.join(d, "Dw_eta_vs_velocity.csv")))
            self.assertIn("skipped Nf_vs_cells", p.stdout)  # one cell count only
            with open(os.path.join(d, "fits.csv")) as f:
                fits = {row.split(",")[1]: [float(x) for x in row.split(",")[2:4]] for row in f.read().splitlines()[1:]}
            for quantity in ("D_w", "eta"):
                w, err = fits[quantity]
                self.assertLess(abs(w - 2.0), 0.05, quantity)
                self.assertLess(err, 0.05, quantity)


class Regression(unittest.TestCase):
    def test_reference_impacts_are_reproduced_and_a_perturbation_is_caught(self):
        refs = load_reference(os.path.join(REPO, "data", "reference_impacts.jsonl"))
        self.assertGreaterEqual(len(refs), 3)
        for ref in refs:
            result = run(ImpactSettings(**inputs_of(ref)), progress=None)
            self.assertEqual(mismatches(ref, result), [], "physics drifted from data/ for %s" % inputs_of(ref))
        # the bands hold what another machine's round-off does, yet 10 % weaker interfaces move the damaging
        # reference out of them
        damaging = max(refs, key=lambda r: r["D_w"] if r["D_w"] < 0.9 else -1)
        inputs = dict(inputs_of(damaging), Cn=0.9 * damaging["Cn"])
        self.assertNotEqual(mismatches(damaging, run(ImpactSettings(**inputs), progress=None)), [])

    def test_tight_references_are_the_default_impacts(self):
        # data/tight_impacts.jsonl (bench_impact.py --tight) holds whole impacts solved at tol 1e-6: they stay the
        # impacts the defaults run, or a change of the default physics would compare runs against other impacts
        refs = load_reference(os.path.join(REPO, "data", "tight_impacts.jsonl"))
        for ref in refs:
            self.assertLessEqual(ref["tol"], 1e-6)
            self.assertGreaterEqual(ref["max_sweeps"], 20000)
            self.assertLess(ref["energy_closure_error"], 1e-9)
        defaults = dict(vars(ImpactSettings().checked()))
        main = tight_reference_of(defaults, refs)
        self.assertIsNotNone(main, "no tight reference of the main job")
        self.assertEqual((main["velocity"], main["seed"], main["cells"]), (6.0, 0, 100))
        for ref in refs:
            self.assertTrue(same_impact(dict(defaults, velocity=ref["velocity"], seed=ref["seed"]), ref),
                            "tight reference %g m/s seed %d is not a default impact" % (ref["velocity"], ref["seed"]))
        self.assertIsNone(tight_reference_of(dict(defaults, cells=101), refs))
        self.assertIsNone(tight_reference_of(dict(defaults, Cn=0.9 * defaults["Cn"]), refs))
        # every case has a second tight run by another iteration (4 domains), which shows how closely it is determined
        for ref in refs:
            domains = sorted(t["domains"] for t in tight_references_of(ref, refs))
            self.assertGreaterEqual(len(domains), 2)
            self.assertEqual(domains[:1] + domains[-1:], [1, 4])

    def test_errors_against_several_tight_runs_are_measured_outside_their_range(self):
        self.assertEqual(off_range(0.5, [0.4, 0.6]), 0.0)
        self.assertAlmostEqual(off_range(0.66, [0.4, 0.6]), 10.0)
        self.assertAlmostEqual(off_range(0.36, [0.6, 0.4]), -10.0)
        self.assertEqual(off_range(12, [10, 11], relative=False), 1)
        self.assertEqual(off_range(0.0, [0.0]), 0.0)
        tights = [dict(D_w=0.50, e_k2=0.100, N_f=30), dict(D_w=0.51, e_k2=0.106, N_f=32)]
        e = errors_against(dict(D_w=0.505, e_k2=0.104, N_f=33), tights)
        self.assertAlmostEqual(e["first"]["D_w"], 1.0)
        self.assertAlmostEqual(e["first"]["e_k2"], 4.0)
        self.assertEqual(e["first"]["N_f"], 3)
        self.assertEqual((e["range"]["D_w"], e["range"]["e_k2"], e["range"]["N_f"]), (0.0, 0.0, 1))
        self.assertFalse(meets_criterion(e["first"]))  # e_k2 4 % and N_f +3 off the first
        self.assertTrue(meets_criterion(e["range"]))   # inside the range but for one fragment
        self.assertFalse(meets_criterion(dict(e["range"], D_w=-1.01)))


if __name__ == "__main__":
    unittest.main()
