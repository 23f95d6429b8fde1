"""yade-bcm: bonded-cell fracture of brittle particles in YADE (Python side).

Import inside YADE, i.e. in a script run with ``scripts/yade-bcm -n -x script.py``.
"""
try:
    from yade import wrapper as _wrapper
except ImportError as exc:  # plain python, not YADE
    raise ImportError("bcm must be imported inside YADE: run your script with scripts/yade-bcm -x script.py") from exc

if not hasattr(_wrapper, "BondedCellMat"):
    raise ImportError("the yade-bcm plug-in is not loaded in this YADE (BondedCellMat missing); "
                      "run scripts/setup, then start YADE with scripts/yade-bcm")

__version__ = "0.1.0"

from yade.wrapper import BondedCellMat, BondedInterfaceGeom, BondedInterfacePhys, FlightTimeStepper, MoreauJeanSolver  # noqa: E402,F401

from . import shapes  # noqa: E402,F401
from ._native import native  # noqa: E402,F401
from .neper import TessFormatError, read_tess  # noqa: E402,F401
from .particle import Interface, Particle, build_cells, build_particle, random_orientation  # noqa: E402,F401
from . import scene  # noqa: E402,F401
from .fragments import Fragment, Fragments  # noqa: E402,F401
from .vtk import VTKWriter  # noqa: E402,F401
