#include "InnerImpulses.hpp"
#ifdef BCM_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace bcm {
namespace solver {

#ifdef BCM_HAVE_CHOLMOD
	struct InnerImpulses::Factor : Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> {
		Factor() { cholmod().print = 0; } // a singular matrix is an answer here (refused), not a warning to print
		// CHOLMOD's estimate (smallest over largest diagonal of L, squared): a singular matrix can factorise
		// with a round-off pivot
		double reciprocalCondition() { return cholmod_rcond(m_cholmodFactor, &cholmod()); }
	};
#else
	struct InnerImpulses::Factor : Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> {
		double reciprocalCondition()
		{
			const auto d = vectorD();
			return d.minCoeff() / d.cwiseAbs().maxCoeff();
		}
	};
#endif

	InnerImpulses::InnerImpulses()  = default;
	InnerImpulses::~InnerImpulses() = default;

	namespace {
		// H_k's block for one side: the impulse's force and moment on that member, per unit impulse
		Eigen::Matrix<double, 6, 3> sideBlock(const Vec3& arm, double sign)
		{
			Eigen::Matrix<double, 6, 3> m;
			m.topRows<3>()    = sign * Mat3::Identity();
			m.bottomRows<3>() = sign * skew(arm);
			return m;
		}
	}

	bool InnerImpulses::factorize(int members, const std::vector<InnerPoint>& points)
	{
		members_ = 0;
		if (members < 2) return false;
		const int                            n = 6 * (members - 1); // member 0 left out
		std::vector<Eigen::Triplet<double>> entries;
		entries.reserve(points.size() * 4 * 36);
		for (const InnerPoint& p : points) {
			const int                         ids[2]    = { p.a, p.b };
			const Eigen::Matrix<double, 6, 3> blocks[2] = { sideBlock(p.ra, -1), sideBlock(p.rb, 1) };
			for (int i = 0; i < 2; ++i)
				for (int j = 0; j < 2; ++j) {
					if (ids[i] == 0 || ids[j] == 0) continue;
					const Eigen::Matrix<double, 6, 6> block = blocks[i] * p.weight * blocks[j].transpose();
					for (int r = 0; r < 6; ++r)
						for (int c = 0; c < 6; ++c) entries.emplace_back(6 * (ids[i] - 1) + r, 6 * (ids[j] - 1) + c, block(r, c));
				}
		}
		Eigen::SparseMatrix<double> A(n, n);
		A.setFromTriplets(entries.begin(), entries.end());
		factor_ = std::make_unique<Factor>();
		factor_->compute(A);
		// a singular H W Hᵀ (members not held together) fails, or factorises with a round-off pivot
		if (factor_->info() != Eigen::Success || !(factor_->reciprocalCondition() > 1e-13)) {
			factor_.reset();
			return false;
		}
		members_ = members;
		return true;
	}

	std::vector<Vec3> InnerImpulses::solve(const std::vector<InnerPoint>& points, const std::vector<MemberLoad>& loads) const
	{
		Eigen::VectorXd rhs(6 * (members_ - 1));
		for (int m = 1; m < members_; ++m) {
			rhs.segment<3>(6 * (m - 1))     = loads[size_t(m)].force;
			rhs.segment<3>(6 * (m - 1) + 3) = loads[size_t(m)].moment;
		}
		const Eigen::VectorXd z = factor_->solve(rhs);
		std::vector<Vec3>     impulses;
		impulses.reserve(points.size());
		for (const InnerPoint& p : points) {
			Vec3 rho = Vec3::Zero();
			if (p.a != 0) rho -= sideBlock(p.ra, 1).transpose() * z.segment<6>(6 * (p.a - 1));
			if (p.b != 0) rho += sideBlock(p.rb, 1).transpose() * z.segment<6>(6 * (p.b - 1));
			impulses.push_back(p.weight * rho);
		}
		return impulses;
	}

	std::vector<MemberLoad> loadsOf(int members, const std::vector<InnerPoint>& points, const std::vector<Vec3>& impulses)
	{
		std::vector<MemberLoad> loads(static_cast<size_t>(members));
		for (size_t k = 0; k < points.size(); ++k) {
			const InnerPoint& p = points[k];
			loads[size_t(p.b)].force += impulses[k];
			loads[size_t(p.b)].moment += p.rb.cross(impulses[k]);
			loads[size_t(p.a)].force -= impulses[k];
			loads[size_t(p.a)].moment -= p.ra.cross(impulses[k]);
		}
		return loads;
	}

} // namespace solver
} // namespace bcm
