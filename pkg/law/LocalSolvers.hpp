// Exact solution of the local problem of one contact point, in its frame (n, t1, t2):
//     u = W r + c,
// W the point's 3×3 Delassus block (symmetric positive definite), c the part of u that does not depend
// on this point's impulse r (other impulses, free velocity, and the law's shifts: gap/h, opening/h,
// restitution).  Pure functions: no scene, no state.
#pragma once
#include <Eigen/Core>
#include <Eigen/Dense>

namespace bcm {
namespace law {

	using Vec2 = Eigen::Matrix<double, 2, 1>;
	using Vec3 = Eigen::Matrix<double, 3, 1>;
	using Mat2 = Eigen::Matrix<double, 2, 2>;
	using Mat3 = Eigen::Matrix<double, 3, 3>;

	// argmin ½ xᵀ S x + dᵀ x over the disk |x| <= radius (S symmetric positive definite): the exact
	// trust-region step, by Newton on the secular equation 1/|x(λ)| = 1/radius.
	Vec2 minimizeInDisk(const Mat2& S, const Vec2& d, double radius);

	// The parts of a cohesive point's local problem that depend on W only, factorised once per step and
	// reused by every sweep: W's normal terms, and the two 2×2 matrices a disk minimisation can need —
	// the Schur complement S = W_tt - W_tn W_ntᵀ/W_nn (normal free) and W_tt (tension cap binding) —
	// each with its inverse and eigen-decomposition.
	// The eigen-decomposition is made on the first minimisation whose optimum lies on the circle, not before: a
	// step's points each use one of their two operators at most, a sticking point neither (the same values when made).
	struct DiskOperator {
		Mat2 inverse;
		mutable Mat2 vectors;            // A itself until decomposed
		mutable Vec2 values;
		mutable bool decomposed = false;
		DiskOperator() = default;
		explicit DiskOperator(const Mat2& A);
		void decompose() const;
	};
	struct CohesiveOperator {
		double       Wnn = 1;
		Vec2         Wtn = Vec2::Zero();
		DiskOperator schur, tangential;
		CohesiveOperator() = default;
		explicit CohesiveOperator(const Mat3& W);
	};

	// minimizeInDisk with the matrix given by its DiskOperator.  `lambda`, if given, is the multiplier of
	// the disk constraint: a start for the secular equation in, the solution's out (0 inside the disk).
	// Sweeps reuse a point's last multiplier, so that a point sliding the same way converges in one or
	// two Newton steps instead of five to ten.
	Vec2 minimizeInDisk(const DiskOperator& S, const Vec2& d, double radius, double* lambda = nullptr);

	// Intact interface point (rigid-plastic cohesive law, MODEL.md eqs. 6–7):
	//   u_n >= 0, r_n + tensionCap >= 0, (r_n + tensionCap)·u_n = 0     (shifted Signorini)
	//   |r_t| <= shearCap;  u_t != 0  =>  r_t = -shearCap·u_t/|u_t|      (Tresca)
	// with u_n = opening rate including Δ_n/h, u_t likewise with Δ_t/h (folded into c).  This is the
	// minimisation of ½ rᵀWr + cᵀr over [-tensionCap, ∞) × disk(shearCap), solved exactly, W's
	// off-diagonal terms included.
	Vec3 solveCohesive(const Mat3& W, const Vec3& c, double tensionCap, double shearCap);
	// What the last solve of a point found, to start its next solve there (sweeps reuse them): the disk
	// multipliers with the normal free and with the tension cap binding (see minimizeInDisk), and whether
	// the tension cap bound.
	struct CohesiveHints {
		double schur = 0, tangential = 0;
		bool   tensionBound = false;
	};
	// The same, factorised; hints optional, in/out.  A point whose tension cap bound last time is tried that
	// way first, which needs one disk minimisation instead of two when it still binds (the same optimum: the
	// problem is convex, and the normal impulse's optimality condition is checked).
	Vec3 solveCohesive(const CohesiveOperator& W, const Vec3& c, double tensionCap, double shearCap, CohesiveHints* hints = nullptr);

	// Cohesionless point (failed interface, contact, plane): Signorini–Coulomb,
	//   r_n >= 0, u_n >= 0, r_n·u_n = 0;  |r_t| <= mu·r_n;  u_t != 0  =>  r_t = -mu·r_n·u_t/|u_t|.
	// Solved exactly: separation, sticking (r = -W⁻¹c), or sliding (a 1-D equation for the sliding
	// direction, Newton from `previous`'s direction, with a bracketing fallback).  Winv = W⁻¹.
	Vec3 solveSignoriniCoulomb(const Mat3& W, const Mat3& Winv, const Vec3& c, double mu, const Vec3& previous);

	// Residual of the Signorini–Coulomb conditions at (r, u = W r + c), scaled by |W|·|r| + |c|: 0 at the
	// solution.  For tests and diagnostics.
	double signoriniCoulombResidual(const Vec3& r, const Vec3& u, double mu);
	double cohesiveResidual(const Vec3& r, const Vec3& u, double tensionCap, double shearCap);

} // namespace law
} // namespace bcm
