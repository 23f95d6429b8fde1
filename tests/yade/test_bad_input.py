"""Bad input at every public entry point: a clear message naming the parameter, the value and the valid
range, before anything runs; the launcher says how to fix a missing installation."""
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
SCRIPTS = os.path.normpath(os.path.join(HERE, "..", "..", "scripts"))


def command(*args, env=None):
    return subprocess.run(list(args), capture_output=True, text=True, env=env)


def impact(*options):
    return command(os.path.join(SCRIPTS, "yade-bcm"), "-n", "-x", os.path.join(SCRIPTS, "impact.py"), *options)


class ImpactOptions(unittest.TestCase):
    def test_invalid_values_name_the_option_and_the_range(self):
        for options, expected in ((["--Cn", "-1"], "--Cn: Cn = -1.0 is invalid: must be a finite number in [0, inf)"),
                                  (["--density", "nan"], "--density: density = nan is invalid"),
                                  (["--en", "1.5"], "--en: en = 1.5 is invalid: must be a finite number in [0, 1]"),
                                  (["--dt", "0"], "--dt: dt = 0.0 is invalid"),
                                  (["--cells", "0"], "--cells: cells = 0 is invalid: must be an integer in [1, 1000000]"),
                                  (["--mu", "-0.1"], "--mu: mu = -0.1 is invalid"),
                                  (["--Gf", "-2"], "--gfn: Gfn = -2.0 is invalid"),
                                  (["--velocity", "0.1"], "sqrt(4 g R)"),
                                  (["--relaxation", "2"], "--relaxation: relaxation = 2.0 is invalid: must be a finite number in (0, 2)"),
                                  (["--rigid-after=-1e-5"], "--rigid-after: rigid_after = -1e-05 is invalid: must be a finite number in [0, inf)"),
                                  (["--rigid-wake-speed", "-1"], "--rigid-wake-speed: rigid_wake_speed = -1.0 is invalid"),
                                  (["--anderson-restart", "0.9"], "--anderson-restart: anderson_restart = 0.9 is invalid: must be a finite number in [1, inf)")):
            p = impact(*options)
            self.assertEqual(p.returncode, 2, options)
            self.assertIn(expected.lower(), p.stderr.lower(), options)

    def test_unknown_options_and_unwritable_outputs_stop_before_the_run(self):
        p = impact("--velocty", "3")
        self.assertEqual(p.returncode, 2)
        self.assertIn("unrecognized arguments: --velocty", p.stderr)
        p = impact("--plot", "/proc/forbidden.png")
        self.assertEqual(p.returncode, 2)
        self.assertIn("--plot /proc/forbidden.png: cannot write there", p.stderr)
        self.assertNotIn("impact: step", p.stderr)


class OtherScripts(unittest.TestCase):
    def test_sweep_and_plot_reject_bad_arguments(self):
        py = "/usr/bin/python3"
        p = command(py, os.path.join(SCRIPTS, "sweep.py"), "/nonexistent/runs.jsonl", "--velocity", "3")
        self.assertEqual(p.returncode, 2)
        self.assertIn("cannot write there (No such file or directory)", p.stderr)
        p = command(py, os.path.join(SCRIPTS, "sweep.py"), "/tmp/runs.jsonl", "--seeds", "5-2")
        self.assertIn("--seeds '5-2'", p.stderr)
        p = command(py, os.path.join(SCRIPTS, "plot.py"), "/nonexistent.jsonl")
        self.assertEqual(p.returncode, 2)
        self.assertIn("/nonexistent.jsonl: no such file", p.stderr)


class Launcher(unittest.TestCase):
    def test_a_missing_installation_is_reported_with_the_command_that_fixes_it(self):
        env = dict(os.environ, BCM_PREFIX="/nonexistent/prefix", BCM_BUILD_DIR="/nonexistent/build")
        p = command(os.path.join(SCRIPTS, "yade-bcm"), "-n", env=env)
        self.assertEqual(p.returncode, 127)
        self.assertIn("YADE not found", p.stderr)
        self.assertIn("scripts/setup", p.stderr)


if __name__ == "__main__":
    unittest.main()
