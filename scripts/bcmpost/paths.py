"""Output paths checked before a long run starts, so that no run is lost to a bad path."""
import os


def cannot_write(path):
    """None if `path` can be written (created or appended to), else the reason. Tries it for real:
    permission bits say nothing to root, and some file systems refuse new files anyway."""
    existed = os.path.exists(path)
    if os.path.isdir(path):
        return "is a folder"
    try:
        with open(path, "a"):
            pass
    except OSError as e:
        return e.strerror or str(e)
    if not existed:
        os.unlink(path)
    return None
