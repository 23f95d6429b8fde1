// The impulses inside a fragment that moves as one rigid body: what its inner points must carry so that
// every member cell follows the fragment's motion.  Used to check that a rigid motion is a solution of
// the full step (MoreauJeanSolver.rigidIntact).  Pure C++.
#pragma once
#include "ContactProblem.hpp"
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <memory>
#include <vector>

namespace bcm {
namespace solver {

	// A point joining members a and b of a fragment (indices into its member list); the impulse acts on b and
	// its opposite on a.  Lever arms from the members' centres, all vectors in one frame (the fragment's).
	struct InnerPoint {
		int    a, b;
		Vec3   ra, rb;
		Mat3   weight; // symmetric, positive semi-definite: the norm below counts ρᵀ weight⁺ ρ, so a larger point takes
		               // a larger share, and a direction weight maps to 0 is one the point cannot take (ρ has none of it)
	};

	// What a member needs from the inner points: force and moment about its centre (same frame).
	struct MemberLoad {
		Vec3 force  = Vec3::Zero();
		Vec3 moment = Vec3::Zero();
	};

	// The inner impulses ρ of least Σ ρ_kᵀ weight_k⁺ ρ_k (ρ_k in the range of weight_k) with H ρ = the members' loads.  Inner impulses add up to
	// zero force and moment, so the loads must too (they do when the fragment's own motion balances the
	// outer impulses); member 0's balance then follows from the others' and its rows are left out.
	// H W Hᵀ (6(n-1) unknowns) is factorised once and kept: the points' lever arms in the fragment's frame do not
	// change while it moves rigidly.
	class InnerImpulses {
	public:
		// false if H W Hᵀ is singular: the points do not hold the members together (fewer than 3 non-collinear
		// points across a cut)
		bool factorize(int members, const std::vector<InnerPoint>& points);
		bool factorized() const { return members_ > 0; }
		std::vector<Vec3> solve(const std::vector<InnerPoint>& points, const std::vector<MemberLoad>& loads) const;

		InnerImpulses();
		~InnerImpulses();

	private:
		// CHOLMOD's supernodal Cholesky when built with it (a 10,000-cell particle: seconds, where Eigen's
		// simplicial LDLᵀ takes minutes), else Eigen's
		struct Factor;
		int                     members_ = 0;
		std::unique_ptr<Factor> factor_;
	};

	// The loads the impulses ρ put on the members (H ρ).
	std::vector<MemberLoad> loadsOf(int members, const std::vector<InnerPoint>& points, const std::vector<Vec3>& impulses);

} // namespace solver
} // namespace bcm
