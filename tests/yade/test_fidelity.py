"""The fidelity study (scripts/fidelity.py): its plan covers every variant at every velocity and seed, seed
after seed; its report recovers ω* from runs that follow the paper's forms, in both surface conventions;
bad arguments are refused before anything runs. No impact is run here (the study's runs are impact.py's)."""
import importlib.util
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
SCRIPTS = os.path.normpath(os.path.join(HERE, "..", "..", "scripts"))


def load_fidelity():
    spec = importlib.util.spec_from_file_location("fidelity", os.path.join(SCRIPTS, "fidelity.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def synthetic_run(variant, velocity, seed, omega_star):
    """A result shaped like impact.py's, with D_w on the paper's form at ω = v²/8 and G_f = 1."""
    omega = velocity ** 2 / 8
    D = (omega / omega_star) ** 2 / (1 + (omega / omega_star) ** 2)
    W_k_minus = 1e-5
    s_total = W_k_minus / omega  # G_f = 1
    run = {"fidelity_variant": variant, "velocity": velocity, "seed": seed, "Gfn": 1.0, "W_k_minus": W_k_minus,
           "W_k_plus": 0.1 * W_k_minus, "s_total": s_total, "s_failed": D * s_total, "W_f": D * s_total,
           "W_f_total": s_total, "omega": omega, "D_w": D, "eta": D * s_total / W_k_minus, "e_k2": 0.1,
           "chi": 0.1 * W_k_minus / (D * s_total), "wall_time_s": 10.0}
    for key in ("W_fracture_stored", "W_plastic", "W_stored", "W_friction_plane", "W_friction_cells",
                "W_collision_plane", "W_collision_cells"):
        run[key] = 0.0
    return run


class Plan(unittest.TestCase):
    def test_screening_covers_every_variant_velocity_and_seed_seed_after_seed(self):
        f = load_fidelity()
        plan = f.screening_plan([1, 2])
        variants = [name for name, _ in f.FACTORIAL + f.ONE_AT_A_TIME]
        self.assertEqual(len(variants), 17)
        self.assertEqual(len(plan), 17 * 4 * 2)
        self.assertEqual(len({tag for tag, _ in plan}), len(plan))
        self.assertEqual({tag[2] for tag, _ in plan[:68]}, {1})  # the first seed's block is complete first
        default = dict((tag, o) for tag, o in plan)[("reversible/interface/ellipse", 4.0, 1)]
        self.assertEqual(default[default.index("--end-time") + 1], repr(90e-6))  # max(60 µs, 360 µs / v)
        quiet = dict((tag, o) for tag, o in plan)[("quiet end", 10.0, 2)]
        self.assertNotIn("--end-time", quiet)

    def test_confirmation_matches_omega_across_fracture_energies(self):
        f = load_fidelity()
        by_gf = {}
        for tag, options in f.confirmation_plan([0]):
            Gf = float(options[options.index("--Gf") + 1])
            by_gf.setdefault(Gf, []).append(tag[1] ** 2 / Gf)
        self.assertEqual(sorted(by_gf), [0.5, 1.0, 2.0])
        for Gf, values in by_gf.items():  # ω ∝ v²/G_f: the same four values for every G_f
            for a, b in zip(values, by_gf[1.0]):
                self.assertAlmostEqual(a / b, 1.0, delta=1e-4)


class Report(unittest.TestCase):
    def test_report_recovers_omega_star_in_both_surface_conventions(self):
        f = load_fidelity()
        runs = [synthetic_run("a", v, s, 3.0) for v in (4.0, 5.5, 7.5, 10.0) for s in (1, 2)]
        runs += [synthetic_run("b", v, 1, 1.5) for v in (4.0, 5.5, 7.5, 10.0)]
        rows = {r["variant"]: r for r in f.summarise(runs, "interfaces")}
        self.assertAlmostEqual(rows["a"]["omega_star_D"], 3.0, delta=1e-6)
        self.assertAlmostEqual(rows["b"]["omega_star_D"], 1.5, delta=1e-6)
        self.assertAlmostEqual(rows["a"]["peak_eta_fit"], 1 / 6.0, delta=1e-3)
        faces = {r["variant"]: r for r in f.summarise(runs, "faces")}
        self.assertAlmostEqual(faces["a"]["omega_star_D"], 1.5, delta=1e-6)  # ω halves, D_w does not change
        with tempfile.TemporaryDirectory() as out:
            f.write_report(out, "screening", runs, 24)
            with open(os.path.join(out, "screening.md")) as fh:
                text = fh.read()
            self.assertIn("12 of its 24 runs", text)
            self.assertIn("| a | 8 (2) | 3 ± ", text)
            for name in ("screening_D_w_interfaces.png", "screening_eta_faces.png"):
                self.assertTrue(os.path.getsize(os.path.join(out, name)) > 0)

    def test_collapse_compares_fracture_energies_at_equal_omega_seed_by_seed(self):
        f = load_fidelity()
        runs = []
        for Gf, shift in ((0.5, 0.0), (1.0, 0.02), (2.0, 0.05)):
            for seed in (0, 1):
                r = synthetic_run("default, G_f=%g" % Gf, 6.0 * math.sqrt(Gf), seed, 3.0)
                r.update(Gfn=Gf, omega=6.0 ** 2 / 8 * (1 + 0.01 * seed), D_w=0.3 + shift)  # each seed its own ω
                runs.append(r)
        (omega, spreads), = f.collapse_across_fracture_energies(runs)
        self.assertAlmostEqual(omega, 4.5 * 1.005)
        self.assertEqual(len(spreads), 2)
        for d in spreads:
            self.assertAlmostEqual(d, 0.05)

    def test_unknown_variant_and_bad_jobs_are_refused_by_name(self):
        for args, word in ((["--only", "no such"], "--only"), (["--jobs", "0"], "--jobs")):
            with tempfile.TemporaryDirectory() as out:
                p = subprocess.run(["/usr/bin/python3", os.path.join(SCRIPTS, "fidelity.py"), "--out", out] + args,
                                   capture_output=True, text=True)
                self.assertEqual(p.returncode, 2)
                self.assertIn(word, p.stderr)
                self.assertEqual(os.listdir(out), [])


if __name__ == "__main__":
    unittest.main()
