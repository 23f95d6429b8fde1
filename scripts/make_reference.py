"""Regenerates data/reference_impacts.jsonl, the reference impacts of the regression check.

    scripts/yade-bcm -n -x scripts/make_reference.py [--check]

Do this on purpose only, when a change of the physics or of the solver is intended: commit the new file
with the reason in the message. --check reruns the references and reports differences instead.
"""
import json
import os
import sys

from bcm.impact import ImpactSettings, TIMING_KEYS, run
from bcmpost.regression import inputs_of, load_reference, mismatches

PATH = os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "..", "data", "reference_impacts.jsonl")
#: small, fast impacts covering no damage, moderate damage, shattering, a shear-weak material, and moderate
#: damage with rigid fragments; at most 1000 sweeps per step, so that the no-damage case (an intact cluster:
#: NLGS at its limit) stays short
CASES = (
    ImpactSettings(cells=20, seed=0, velocity=0.5, window=3e-5, max_sweeps=1000),
    ImpactSettings(cells=20, seed=1, velocity=4.0, window=3e-5, max_sweeps=1000),
    ImpactSettings(cells=20, seed=2, velocity=10.0, window=3e-5, max_sweeps=1000),
    ImpactSettings(cells=12, seed=3, velocity=6.0, Ct=0.5e6, mu=0.2, window=3e-5, max_sweeps=1000),
    ImpactSettings(cells=20, seed=1, velocity=4.0, window=3e-5, max_sweeps=1000, rigid_after=5e-6),
)

if "--check" in sys.argv[1:]:
    bad = 0
    for ref in load_reference(PATH):
        diff = mismatches(ref, run(ImpactSettings(**inputs_of(ref)), progress=None))
        bad += bool(diff)
        print("%s: %s" % (inputs_of(ref), "same" if not diff else diff))
    sys.exit(1 if bad else 0)
with open(PATH, "w") as f:
    for case in CASES:
        result = run(case, progress=None)
        for k in TIMING_KEYS:
            result.pop(k)
        f.write(json.dumps(result, allow_nan=False) + "\n")
        print("%s: D_w = %.4f, N_f = %d, %d steps" % (case, result["D_w"], result["N_f"], result["steps"]))
print("wrote %s" % os.path.normpath(PATH))
