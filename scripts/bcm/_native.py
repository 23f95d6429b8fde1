"""Loads the compiled half of the package (_bcm_native.so), installed next to the plug-in in YADE's library folder."""
import os
import sys

from yade import config

_folder = os.path.join(config.libDir, "bcm")
if _folder not in sys.path:
    sys.path.insert(0, _folder)
try:
    import _bcm_native as native  # noqa: E402
except ImportError as exc:
    raise ImportError("yade-bcm's native module is missing from %s; run scripts/setup" % _folder) from exc
