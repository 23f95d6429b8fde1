"""Plain YADE use: after the plug-in's install step, a script run by the bare YADE executable (no
launcher, no PYTHONPATH) imports bcm and bcmpost, the copies installed next to YADE, and runs an impact."""
import filecmp
import json
import os
import subprocess
import sys
import tempfile
import unittest

from yade import config

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
SCRIPTS = os.path.normpath(os.path.join(HERE, "..", "..", "scripts"))
YADE = os.path.join(config.prefix, "bin", "yade" + config.suffix)
INSTALLED = os.path.join(config.libDir, "py-bcm")

SCRIPT = """
import json, sys
import bcm, bcmpost.quantities
from bcm.impact import ImpactSettings, run
r = run(ImpactSettings(cells=6, velocity=4.0, end_time=5e-6), progress=None)
with open(sys.argv[1], "w") as f:
    json.dump({"bcm": bcm.__file__, "bcmpost": bcmpost.quantities.__file__, "N_cells": r["N_cells"],
               "closure": r["energy_closure_error"]}, f)
"""


class PlainYade(unittest.TestCase):
    def test_a_script_run_by_the_bare_yade_executable_imports_bcm(self):
        with tempfile.TemporaryDirectory() as d:
            script, out = os.path.join(d, "my_script.py"), os.path.join(d, "out.json")
            with open(script, "w") as f:
                f.write(SCRIPT)
            env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "BCM_SCRIPTS")}
            p = subprocess.run([YADE, "-n", "-x", script, out], cwd=d, env=env, capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr[-2000:])
            with open(out) as f:
                r = json.load(f)
        self.assertEqual(os.path.dirname(os.path.dirname(r["bcm"])), INSTALLED)
        self.assertEqual(os.path.dirname(os.path.dirname(r["bcmpost"])), INSTALLED)
        self.assertEqual(r["N_cells"], 6)
        self.assertLess(r["closure"], 1e-9)

    def test_the_installed_packages_are_the_checkouts(self):
        # scripts/test installs before testing: a difference means the install rules miss a file
        for package in ("bcm", "bcmpost"):
            mine = sorted(f for f in os.listdir(os.path.join(SCRIPTS, package)) if f.endswith(".py"))
            theirs = sorted(f for f in os.listdir(os.path.join(INSTALLED, package)) if f.endswith(".py"))
            self.assertEqual(mine, theirs, package)
            _, mismatch, errors = filecmp.cmpfiles(os.path.join(SCRIPTS, package), os.path.join(INSTALLED, package), mine, shallow=False)
            self.assertEqual(mismatch + errors, [], package)

    def test_the_launcher_still_prefers_the_checkout(self):
        import bcm
        self.assertEqual(os.path.dirname(os.path.dirname(os.path.abspath(bcm.__file__))), SCRIPTS)


if __name__ == "__main__":
    unittest.main()
