// Range checks with messages that name the parameter, its value and the valid range.
// Pure C++ (no YADE): used by the YADE classes and by the Python-facing builders alike.
#pragma once
#include <stdexcept>
#include <string>

namespace bcm {

// An interval of admissible values; bounds may be open or closed, infinite bounds are open.
struct Range {
	double lo, hi;
	bool   loOpen, hiOpen;
	static Range nonNegative();          // [0, inf)
	static Range positive();             // (0, inf)
	static Range closed(double lo, double hi); // [lo, hi]
	bool        contains(double v) const; // false for NaN and infinities
	std::string describe() const;         // e.g. "[0, inf)"
};

// Empty string when `value` lies in `range`, otherwise a one-line explanation such as
// "BondedCellMat.Cn = -1 is invalid: tensile strength C_n [Pa] must lie in [0, inf)".
std::string rangeViolation(const std::string& name, double value, const Range& range, const std::string& meaning);

// Throws std::invalid_argument (Python: ValueError) with the message above.
void requireInRange(const std::string& name, double value, const Range& range, const std::string& meaning);

} // namespace bcm
