// The laws' residual Σ_α |e_α|² of a step's points (ContactProblem.hpp), the test by which NLGS knows every law holds.
// A solve runs it every few sweeps; what it reads of the points does not change within the solve, so it is copied once
// into blocks of four points, field by field, and evaluated four points at a time where the processor has AVX2.  The
// lanes repeat the scalar operations one by one, without fused multiply-adds, and the terms are added one after the
// other in the points' order: the same bits as the scalar sum, on any machine (C++ test).
#pragma once
#include "ContactProblem.hpp"
#include "common/Processor.hpp"
#include <vector>

namespace bcm {
namespace solver {

	class LawResidual {
	public:
		// pointAt(i): the i-th point of the sum (its order); vectorised: the four-lane build where the processor has it
		template <class PointAt> LawResidual(size_t n, PointAt pointAt, bool vectorised) : n(n), vectorised(vectorised && processorHasAvx2())
		{
			blocks.resize((n + 3) / 4);
			for (size_t i = 0; i < n; ++i) set(i, pointAt(i));
		}
		// |e_i|² for i in [begin, end) into out[i - begin], impulses r_i at impulses[3i..3i+2], with ρ_i = 1 / W_i,nn
		void terms(const std::vector<BodyDofs>& bodies, const double* impulses, size_t begin, size_t end, double* out) const;
		// their sum, added in i's order
		double sum(const std::vector<BodyDofs>& bodies, const double* impulses, size_t begin, size_t end) const;

		struct alignas(32) Block {
			double frame[9][4]; // frame(j, i) at [3 i + j]
			double ra[3][4], rb[3][4], shift[3][4];
			double rho[4], tension[4], shearCap[4], mu[4];
			double cohesive[4]; // 1 for a cohesive point, 0 for a Signorini–Coulomb one
			int    a[4], b[4];
		};

	private:
		void   set(size_t i, const Point& p);
		size_t n;
		bool   vectorised;
		std::vector<Block> blocks;
	};

} // namespace solver
} // namespace bcm
