#include "BondedInterface.hpp"

namespace yade {
YADE_PLUGIN((BondedInterfaceGeom)(BondedInterfacePhys));
}
