"""Campaigns (scripts/campaign.py): campaign files checked before anything runs, the same results from local
processes and from a real Dask LocalCluster, a killed client that resumes, failing runs that do not stop
the campaign. 12-cell impacts of 30 µs; a few seconds each."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import unittest

from bcm.impact import TIMING_KEYS
from bcmpost import campaigns

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
SCRIPTS = os.path.normpath(os.path.join(HERE, "..", "..", "scripts"))
PYTHON = "/usr/bin/python3"
# a LocalCluster of 2 single-threaded worker processes on the loopback interface; prints its address,
# closes when its stdin does. Plain Python: spawning worker processes from inside YADE would rerun YADE.
CLUSTER = """
import sys
from distributed import LocalCluster
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                       dashboard_address=None, worker_dashboard_address=None)
print(cluster.scheduler_address, flush=True)
sys.stdin.read()
cluster.close()
"""


def campaign(*args):
    return subprocess.run([PYTHON, os.path.join(SCRIPTS, "campaign.py")] + list(args), capture_output=True, text=True)


def runs_of(folder):
    """{run_key: run without its timings} of folder/runs.jsonl; fails on a repeated run."""
    out = {}
    with open(os.path.join(folder, "runs.jsonl")) as f:
        for line in f:
            r = json.loads(line)
            assert r["run_key"] not in out, "run repeated: %s" % r["run_key"]
            out[r["run_key"]] = {k: v for k, v in r.items() if k not in TIMING_KEYS}
    return out


def write_campaign(folder, text):
    path = os.path.join(folder, "c.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


class CampaignFiles(unittest.TestCase):
    def test_the_named_campaigns_expand_to_their_grids(self):
        paper = campaigns.load("paper")
        self.assertEqual(campaigns.load("smoke")["seeds"], [0, 1])
        self.assertEqual(paper["seeds"], list(range(10)))
        runs = campaigns.expand(paper)
        self.assertEqual(len(runs), 540)  # 54 conditions: the base point shared by the five grids runs once
        self.assertEqual(len({r[0] for r in runs}), 540)
        shared = [r for r in runs if len(r[2]) == 5]
        self.assertEqual(len(shared), 10)
        self.assertEqual(len(campaigns.expand(campaigns.load("smoke"), seeds=[0])), 4)

    def test_every_impact_option_and_only_those_can_be_set(self):
        p = subprocess.run([os.path.join(SCRIPTS, "yade-bcm"), "-n", "-x", os.path.join(SCRIPTS, "impact.py"), "--help"],
                           capture_output=True, text=True)
        options = set(re.findall(r"(?m)^\s+--([A-Za-z][\w-]*)", p.stdout))
        self.assertIn("velocity", options, p.stdout)
        outputs = {"seed", "vtk", "vtk-every", "dump", "dump-above", "out", "plot", "history", "help"}  # seeds separate; outputs are the campaign's
        expected = {o.replace("-", "_") for o in options - outputs}
        expected = {"warm_start" if o == "no_warm_start" else o for o in expected}
        self.assertEqual(set(campaigns.OPTIONS), expected, "bcmpost.campaigns.OPTIONS is out of step with impact.py's options")
        for option, kind in campaigns.OPTIONS.items():
            if isinstance(kind, tuple):
                self.assertRegex(p.stdout.replace("\n", " "), r"--%s \{%s\}" % (option.replace("_", "-"), ",".join(kind)))

    def test_switches_go_to_impact_py_as_it_reads_them(self):
        # booleans take no value on impact.py's command line: --key / --no-key (warm_start: --no-warm-start or nothing)
        line = campaigns.command_line({"end_guard": True, "rigid_intact": False, "seed": 1, "warm_start": False, "mu": 0.3})
        self.assertEqual(line, ["--end-guard", "--mu", "0.3", "--no-rigid-intact", "--seed", "1", "--no-warm-start"])
        self.assertEqual(campaigns.command_line({"warm_start": True, "end_guard": False}), ["--no-end-guard"])

    def test_a_bad_campaign_file_is_refused_before_anything_runs_naming_the_key(self):
        good = 'description = "x"\nseeds = "0"\n[base]\ncells = 12\n[[grid]]\nname = "v"\nvelocity = [3, 6]\n'
        cases = (("velocty = [3]", "unknown key 'velocty'"),
                 ("cells = 12.5", "cells = 12.5 is invalid: must be an integer"),
                 ('Cn = "strong"', "Cn = 'strong' is invalid: must be a number"),
                 ('shape = "cube"', "shape = 'cube' is invalid: must be one of icosahedron, sphere"),
                 ("warm_start = 1", "warm_start = 1 is invalid: must be true or false"),
                 ("mu = []", "mu = [] is invalid"))
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "out")
            for line, expected in cases:
                p = campaign(write_campaign(d, good + line + "\n"), "--out", out)
                self.assertEqual(p.returncode, 2, (line, p.stderr))
                self.assertIn(expected, p.stderr, line)
                self.assertNotIn("to do", p.stderr)
            for text, expected in ((good.replace('seeds = "0"', 'seeds = "5-2"'), "seeds '5-2'"),
                                   ("task_timeout = -1\n" + good, "task_timeout = -1 is invalid"),
                                   (good.replace("[[grid]]", "colour = 1\n[[grid]]"), "[base]: unknown key 'colour'"),
                                   ("workers = 3\n" + good, "unknown key 'workers'"),
                                   (good.replace('name = "v"\n', ""), "missing key 'name'")):
                p = campaign(write_campaign(d, text), "--out", out)
                self.assertEqual(p.returncode, 2, (text, p.stderr))
                self.assertIn(expected, p.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "runs.jsonl")))
            p = campaign("no_such_campaign", "--out", out)
            self.assertEqual(p.returncode, 2)
            self.assertIn("not one of the named campaigns (paper, smoke)", p.stderr)
            p = campaign("smoke", "--out", out, "--scheduler", "local:0")
            self.assertIn("local:N needs N >= 1", p.stderr)


class Backends(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="bcm-campaign-")
        env = dict(os.environ, PYTHONPATH=SCRIPTS)  # the workers import bcmpost.runner
        cls.cluster = subprocess.Popen([PYTHON, "-c", CLUSTER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                       stderr=subprocess.DEVNULL, text=True, env=env)
        cls.address = cls.cluster.stdout.readline().strip()

    @classmethod
    def tearDownClass(cls):
        cls.cluster.stdin.close()
        cls.cluster.wait()
        shutil.rmtree(cls.tmp)

    def test_1_local_processes_and_a_dask_cluster_give_the_same_runs(self):
        self.assertTrue(self.address.startswith("tcp://127.0.0.1:"), self.address)
        local, dask = os.path.join(self.tmp, "local"), os.path.join(self.tmp, "dask")
        p = campaign("smoke", "--seeds", "0", "--jobs", "2", "--out", local)
        self.assertEqual(p.returncode, 0, p.stderr[-3000:])
        q = campaign("smoke", "--seeds", "0", "--scheduler", self.address, "--out", dask)
        self.assertEqual(q.returncode, 0, q.stderr[-3000:])
        self.assertIn("running on Dask at %s (2 workers" % self.address, q.stderr)
        a, b = runs_of(local), runs_of(dask)
        self.assertEqual(len(a), 4)
        self.assertEqual(a, b)
        with open(os.path.join(dask, "summary.md")) as f:
            summary = f.read()
        self.assertIn("runs: 4 of 4", summary)
        self.assertIn("| D_w | ", summary)  # the ω* fit over the three speeds
        self.assertIn("[Dw_eta_vs_omega_D_w.png](figures/Dw_eta_vs_omega_D_w.png)", summary)
        self.assertTrue(os.path.exists(os.path.join(dask, "figures", "Dw_eta_vs_omega_D_w.png")))

    def test_2_a_killed_client_resumes_without_losing_or_repeating_runs(self):
        first = os.path.join(self.tmp, "dask")  # seed 0 is there (test 1); seed 1 remains
        resumed = os.path.join(self.tmp, "resumed")
        os.makedirs(resumed)
        shutil.copy(os.path.join(first, "runs.jsonl"), resumed)
        cmd = [PYTHON, os.path.join(SCRIPTS, "campaign.py"), "smoke", "--seeds", "0-1", "--scheduler", self.address,
               "--out", resumed, "--progress-every", "1", "--no-summary"]
        client = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
        for line in client.stderr:  # killed as soon as it has written one run of its own, mid-campaign
            if "runs done" in line:
                break
        client.send_signal(signal.SIGKILL)
        client.wait()
        self.assertIn("5/8 runs done", line)
        with open(os.path.join(resumed, "runs.jsonl"), "a") as f:
            f.write('{"velocity": 6.0, "D_w"')  # and as if it had been killed while writing the next one
        again = campaign(*cmd[2:])
        self.assertEqual(again.returncode, 0, again.stderr[-3000:])
        self.assertIn("dropped an incomplete last line", again.stderr)
        self.assertRegex(again.stderr, r"8 runs \(2 grids × seeds 0-1\), [5-8] already in")
        runs = runs_of(resumed)  # no run twice
        self.assertEqual(sorted(runs), sorted(r[0] for r in campaigns.expand(campaigns.load("smoke"))))
        self.assertEqual({k: v for k, v in runs.items() if k in runs_of(first)}, runs_of(first))

    def test_3_a_crashing_run_is_reported_retried_once_and_does_not_stop_the_campaign(self):
        out = os.path.join(self.tmp, "crash")
        os.makedirs(out)
        path = write_campaign(out, 'description = "one good run, one that impact.py refuses"\nseeds = "0"\n'
                                   '[base]\ncells = 6\nend_time = 1e-5\n'
                                   '[[grid]]\nname = "good"\nvelocity = 3.0\n'
                                   '[[grid]]\nname = "bad"\nvelocity = 4.0\nextra = ["--max-sweeps", "0"]\n')
        p = campaign(path, "--out", out, "--scheduler", "local:2")
        self.assertEqual(p.returncode, 1, p.stderr[-3000:])
        self.assertIn("running on Dask at tcp://127.0.0.1:", p.stderr)
        self.assertIn("failed (attempt 1, will retry): impact.py", p.stderr)
        self.assertIn("1 runs failed twice", p.stderr)
        self.assertEqual([r["velocity"] for r in runs_of(out).values()], [3.0])
        with open(os.path.join(out, "failed.jsonl")) as f:
            failed = [json.loads(line) for line in f]
        self.assertEqual([(r["attempt"], r["retried"]) for r in failed], [(1, True), (2, False)])
        for r in failed:
            self.assertIn("--max-sweeps", r["error"])
            self.assertIn("max_sweeps", r["stderr_tail"])
        with open(os.path.join(out, "summary.md")) as f:
            self.assertIn("runs: 1 of 2 in `runs.jsonl`; 1 failed", f.read())

    def test_4_a_run_over_the_task_timeout_is_killed_and_recorded(self):
        out = os.path.join(self.tmp, "timeout")
        p = campaign("smoke", "--seeds", "0", "--out", out, "--jobs", "2", "--task-timeout", "0.01", "--no-summary")
        self.assertEqual(p.returncode, 1)
        with open(os.path.join(out, "failed.jsonl")) as f:
            failed = [json.loads(line) for line in f]
        self.assertEqual(len(failed), 8)  # 4 runs, 2 attempts each
        self.assertTrue(all("over the task timeout of 0.01 s, killed" in r["error"] for r in failed))
        self.assertFalse(os.path.exists(os.path.join(out, "runs.jsonl")) and os.path.getsize(os.path.join(out, "runs.jsonl")))


if __name__ == "__main__":
    unittest.main()
