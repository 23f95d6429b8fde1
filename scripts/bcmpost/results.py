"""Results files of many runs: JSON lines appended one finished run at a time, so that an interrupted
campaign keeps what it finished and resumes where it stopped."""
import json
import os
import sys


def drop_partial_line(path, who):
    """An interruption during a write leaves a last line without its newline: cut it off, so that the
    next run starts on a line of its own."""
    if not os.path.exists(path):
        return
    with open(path, "rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            keep = data.rfind(b"\n") + 1
            f.truncate(keep)
            sys.stderr.write("%s: dropped an incomplete last line of %s (%d bytes)\n" % (who, path, len(data) - keep))


def read_runs(path, key, who):
    """{key(run): run} of the complete runs in the file (other lines are reported and ignored)."""
    runs = {}
    if not os.path.exists(path):
        return runs
    with open(path) as f:
        for n, line in enumerate(f, 1):
            try:
                r = json.loads(line)
                runs[key(r)] = r
            except (ValueError, KeyError, TypeError):
                sys.stderr.write("%s: ignoring line %d of %s (incomplete or not a run)\n" % (who, n, path))
    return runs


def append_run(path, run):
    """Appends one run as a line, flushed and synced before returning."""
    with open(path, "a") as f:
        f.write(json.dumps(run, allow_nan=False) + "\n")
        f.flush()
        os.fsync(f.fileno())
