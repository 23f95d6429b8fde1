#include "Validation.hpp"
#include <cmath>
#include <limits>
#include <sstream>

namespace bcm {

namespace {
	constexpr double inf = std::numeric_limits<double>::infinity();

	std::string formatNumber(double v)
	{
		if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
		std::ostringstream os;
		os.precision(17);
		os << v;
		return os.str();
	}
}

Range Range::nonNegative() { return Range { 0., inf, false, true }; }
Range Range::positive() { return Range { 0., inf, true, true }; }
Range Range::closed(double lo, double hi) { return Range { lo, hi, false, false }; }

bool Range::contains(double v) const
{
	if (!std::isfinite(v)) return false;
	if (loOpen ? !(v > lo) : !(v >= lo)) return false;
	if (hiOpen ? !(v < hi) : !(v <= hi)) return false;
	return true;
}

std::string Range::describe() const
{
	return std::string(loOpen ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) + (hiOpen ? ")" : "]");
}

std::string rangeViolation(const std::string& name, double value, const Range& range, const std::string& meaning)
{
	if (range.contains(value)) return std::string();
	return name + " = " + formatNumber(value) + " is invalid: " + meaning + " must be a finite number in " + range.describe();
}

void requireInRange(const std::string& name, double value, const Range& range, const std::string& meaning)
{
	const std::string msg = rangeViolation(name, value, range, meaning);
	if (!msg.empty()) throw std::invalid_argument(msg);
}

} // namespace bcm
