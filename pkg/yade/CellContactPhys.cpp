#include "CellContactPhys.hpp"

namespace yade {
YADE_PLUGIN((CellContactPhys)(BondedInterfacePhys));

int BondedInterfacePhys::state() const
{
	if (failed) return FAILED;
	for (int f : failedPoints)
		if (f != 0) return AT_THRESHOLD;
	for (Real o : openings)
		if (o > 0) return AT_THRESHOLD;
	for (const Vector2r& s : slips)
		if (s.squaredNorm() > 0) return AT_THRESHOLD;
	return INTACT;
}
}
