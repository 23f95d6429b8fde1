#include "CellContactGeom.hpp"

namespace yade {
YADE_PLUGIN((CellContactGeom)(BondedInterfaceGeom)(CellCellGeom)(CellPlaneGeom));
}
