"""Impacts as independent processes (`scripts/yade-bcm -n -x scripts/impact.py ...`), run by an execution
backend: local processes (one per core) or a Dask distributed cluster.

Each task is one impact in its own process on whichever machine runs it, so a crash or a hang costs that
task only. The caller (the client) is the only one who writes results: `run_tasks` yields each outcome as
it arrives, retrying a failed task once, and the caller appends it with `bcmpost.results.append_run`.
"""
import atexit
import json
import os
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor

SCRIPTS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STDERR_TAIL = 2000


def _scripts_folder(scripts):
    """The folder holding yade-bcm and impact.py on this machine: the client's (same path on every
    worker: a shared file system or the same checkout), unless BCM_SCRIPTS says otherwise here."""
    folder = os.environ.get("BCM_SCRIPTS") or scripts or SCRIPTS
    for name in ("yade-bcm", "impact.py"):
        if not os.path.isfile(os.path.join(folder, name)):
            raise FileNotFoundError("no %s in %s on %s: every worker needs the repository at the client's path "
                                    "(or BCM_SCRIPTS=<repo>/scripts) and scripts/setup run there"
                                    % (name, folder, socket.gethostname()))
    return folder


def run_task(options, timeout=None, scripts=None):
    """One impact.py run with these command-line options, in a process of its own; never raises.
    Returns {"ok": True, "result": dict} or {"ok": False, "error": one line, "stderr_tail": text, "host": name}.
    A run still going after `timeout` seconds is killed with its whole process group."""
    host = socket.gethostname()
    try:
        folder = _scripts_folder(scripts)
    except FileNotFoundError as e:
        return {"ok": False, "error": str(e), "stderr_tail": "", "host": host}
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = f.name
    cmd = [os.path.join(folder, "yade-bcm"), "-n", "-x", os.path.join(folder, "impact.py"), "--out", out] + list(options)
    try:
        # a session of its own: a timeout kills YADE and anything it started, not the worker
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
        with _children_lock:
            _children.add(p)
        try:
            _, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            _, err = p.communicate()
            return {"ok": False, "error": "impact.py %s: over the task timeout of %g s, killed" % (" ".join(options), timeout),
                    "stderr_tail": err[-STDERR_TAIL:], "host": host}
        finally:
            with _children_lock:
                _children.discard(p)
        if p.returncode != 0 or os.path.getsize(out) == 0:
            last = [line for line in err.splitlines() if line.strip()][-1:] or ["(no message)"]
            return {"ok": False, "error": "impact.py %s failed (exit %d): %s" % (" ".join(options), p.returncode, last[0]),
                    "stderr_tail": err[-STDERR_TAIL:], "host": host}
        with open(out) as f:
            return {"ok": True, "result": json.load(f)}
    except (OSError, ValueError) as e:
        return {"ok": False, "error": "impact.py %s: %s" % (" ".join(options), e), "stderr_tail": "", "host": host}
    finally:
        if os.path.exists(out):
            os.unlink(out)


_children = set()
_children_lock = threading.Lock()


def kill_children():
    """Kills the impact processes this process started (their own sessions do not get the terminal's
    Ctrl-C): an interrupted client leaves nothing running behind it."""
    with _children_lock:
        for p in list(_children):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except OSError:
                pass


# a Dask worker or a client that exits while runs are going kills them (they have sessions of their own)
atexit.register(kill_children)


def impact(options):
    """Runs impact.py with the given command-line options (a list of strings); returns its result dict,
    or raises RuntimeError with the end of its stderr."""
    outcome = run_task(options)
    if not outcome["ok"]:
        raise RuntimeError("%s\n%s" % (outcome["error"], outcome["stderr_tail"]))
    return outcome["result"]


class LocalProcesses:
    """Today's backend: `jobs` impacts at a time as processes of this machine."""

    def __init__(self, jobs):
        if jobs < 1:
            raise ValueError("jobs = %d is invalid: must be >= 1" % jobs)
        self.jobs = jobs
        self.description = "%d local process%s" % (jobs, "" if jobs == 1 else "es")
        self._pool = ThreadPoolExecutor(jobs)

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def close(self):
        kill_children()
        self._pool.shutdown(wait=True, cancel_futures=True)


class Dask:
    """A Dask distributed cluster: `tcp://host:port` of a running scheduler, or `local:N` for a LocalCluster
    of N single-threaded worker processes on this machine, listening on the loopback interface only."""

    def __init__(self, address):
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:
            raise RuntimeError("--scheduler needs Dask distributed (Debian: python3-distributed; scripts/setup installs it)") from e
        self._cluster = None
        if address.startswith("local:"):
            n = parse_local_workers(address)
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                         dashboard_address=None, worker_dashboard_address=None)
            self._client = Client(self._cluster)
        else:
            self._client = Client(address, timeout="30s")
        workers = self._client.scheduler_info()["workers"]
        threads = sum(w.get("nthreads", 1) for w in workers.values())
        self.description = "Dask at %s (%d workers, %d threads%s)" % (self._client.scheduler.address, len(workers), threads,
                                                                     "" if workers else ": runs start as workers join")

    def submit(self, fn, *args):
        # pure=False: two attempts of one run are two tasks, not one cached result
        return self._client.submit(fn, *args, pure=False)

    def close(self):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def parse_local_workers(address):
    """N of 'local:N' (ValueError naming the option otherwise)."""
    try:
        n = int(address[len("local:"):])
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError("--scheduler %s is invalid: local:N needs N >= 1 worker processes" % address)
    return n


def backend_for(scheduler=None, jobs=None):
    """The backend of the command-line options --scheduler ADDRESS (Dask) or --jobs N (local, default)."""
    if scheduler:
        return Dask(scheduler)
    return LocalProcesses(jobs or os.cpu_count() or 1)


def run_tasks(tasks, backend, timeout=None, retries=1):
    """Runs every (tag, options) of `tasks` on `backend`; yields (tag, outcome, attempt, final) as outcomes
    arrive, outcome as from run_task. A failed attempt is yielded with final=False when it is retried
    (at most `retries` times), so that the caller can record every failure."""
    arrived = queue.Queue()
    pending = {}

    def submit(tag, options, attempt):
        fut = backend.submit(run_task, list(options), timeout, SCRIPTS)
        pending[id(fut)] = (fut, tag, options, attempt)
        fut.add_done_callback(lambda f: arrived.put(id(f)))

    for tag, options in tasks:
        submit(tag, options, 1)
    try:
        while pending:
            fut, tag, options, attempt = pending.pop(arrived.get())
            try:
                outcome = fut.result()
            except Exception as e:  # the backend lost the task (a worker died): as a failed run
                outcome = {"ok": False, "error": "task lost by the backend: %s: %s" % (type(e).__name__, e),
                           "stderr_tail": "", "host": None}
            final = outcome["ok"] or attempt > retries
            yield tag, outcome, attempt, final
            if not final:
                submit(tag, options, attempt + 1)
    finally:
        for fut, _, _, _ in pending.values():
            fut.cancel()


def parallel(tasks, jobs):
    """Runs impact(options) for each (tag, options) of `tasks` on `jobs` local processes, no retries;
    yields (tag, result or RuntimeError) as they finish."""
    backend = LocalProcesses(jobs)
    try:
        for tag, outcome, _, _ in run_tasks(tasks, backend, retries=0):
            if outcome["ok"]:
                yield tag, outcome["result"]
            else:
                yield tag, RuntimeError("%s\n%s" % (outcome["error"], outcome["stderr_tail"]))
    finally:
        backend.close()


class Progress:
    """Runs done / total, failures and the time left: one line rewritten in place on a terminal, a plain
    line every `every` outcomes otherwise (logs of batch jobs)."""

    def __init__(self, who, total, done=0, stream=sys.stderr, every=10):
        self.who, self.total, self.done, self.failed = who, total, done, 0
        self.stream, self.every = stream, max(1, every)
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.t0, self.new = time.monotonic(), 0

    def line(self):
        elapsed = time.monotonic() - self.t0
        left = self.total - self.done - self.failed
        eta = "~%s left" % _duration(elapsed / self.new * left) if self.new and left else ("done" if not left else "time left unknown")
        return "%s: %d/%d runs done, %d failed, %s elapsed, %s" % (self.who, self.done, self.total, self.failed,
                                                                  _duration(elapsed), eta)

    def update(self, ok):
        if ok:
            self.done += 1
        else:
            self.failed += 1
        self.new += 1
        if self.tty:
            self.stream.write("\r\033[K" + self.line())
        elif self.new % self.every == 0 or self.done + self.failed == self.total:
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def note(self, text):
        """A message of its own line, without breaking the progress line."""
        self.stream.write(("\r\033[K" if self.tty else "") + text + "\n")
        if self.tty:
            self.stream.write(self.line())
        self.stream.flush()

    def finish(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _duration(seconds):
    seconds = int(round(seconds))
    if seconds < 120:
        return "%d s" % seconds
    if seconds < 7200:
        return "%d min" % round(seconds / 60)
    return "%.1f h" % (seconds / 3600)
