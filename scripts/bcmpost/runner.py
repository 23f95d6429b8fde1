"""Impacts as independent processes (one per core): `scripts/yade-bcm -n -x scripts/impact.py ...`."""
import json
import os
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor, as_completed

SCRIPTS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def impact(options, workdir=None):
    """Runs impact.py with the given command-line options (a list of strings); returns its result dict,
    or raises RuntimeError with the end of its stderr."""
    with tempfile.NamedTemporaryFile(suffix=".json", dir=workdir, delete=False) as f:
        out = f.name
    try:
        cmd = [os.path.join(SCRIPTS, "yade-bcm"), "-n", "-x", os.path.join(SCRIPTS, "impact.py"), "--out", out] + list(options)
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0 or os.path.getsize(out) == 0:
            raise RuntimeError("impact.py %s failed (exit %d):\n%s" % (" ".join(options), p.returncode, p.stderr[-2000:]))
        with open(out) as f:
            return json.load(f)
    finally:
        os.unlink(out)


def parallel(tasks, jobs):
    """Runs impact(options) for each (tag, options) of `tasks` on `jobs` processes; yields (tag, result or
    RuntimeError) as they finish."""
    with ThreadPoolExecutor(jobs) as pool:
        futures = {pool.submit(impact, options): tag for tag, options in tasks}
        try:
            for fut in as_completed(futures):
                try:
                    yield futures[fut], fut.result()
                except RuntimeError as e:
                    yield futures[fut], e
        except (KeyboardInterrupt, GeneratorExit):
            for fut in futures:
                fut.cancel()
            raise
