# Runs every tests/yade/test_*.py inside YADE (they need the live `O` and the plug-in's classes).
# Usage: scripts/yade-bcm -n -x tests/yade/run_all.py [SUMMARY_FILE] [--dir FOLDER] [-k PATTERN]
# Writes "passed failed errors skipped" to SUMMARY_FILE when given; exit code 1 on any failure.
import os
import sys
import unittest

# YADE runs scripts through exec(): __file__ is YADE's own, sys.argv[0] is this script.
here = os.path.dirname(os.path.abspath(sys.argv[0]))
args = list(sys.argv[1:])
pattern = None
if "-k" in args:
    i = args.index("-k")
    pattern = args[i + 1]
    del args[i:i + 2]
folder = here
if "--dir" in args:
    i = args.index("--dir")
    folder = os.path.abspath(args[i + 1])
    del args[i:i + 2]
summary_file = args[0] if args else None

sys.path.insert(0, here)
sys.path.insert(0, folder)
loader = unittest.TestLoader()
if pattern:
    loader.testNamePatterns = ["*%s*" % pattern]
suite = loader.discover(folder, pattern="test_*.py", top_level_dir=folder)
result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)

n_fail = len(result.failures) + len(result.unexpectedSuccesses)
n_err = len(result.errors)
n_skip = len(result.skipped)
n_pass = result.testsRun - n_fail - n_err - n_skip
if summary_file:
    with open(summary_file, "w") as f:
        f.write("%d %d %d %d\n" % (n_pass, n_fail, n_err, n_skip))
sys.exit(0 if (n_fail + n_err == 0 and result.testsRun > 0) else 1)
