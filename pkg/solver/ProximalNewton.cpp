#include "ProximalNewton.hpp"
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>

namespace bcm {
namespace solver {

	namespace {
		using Vec6  = Eigen::Matrix<double, 6, 1>;
		using Mat6  = Eigen::Matrix<double, 6, 6>;
		using Mat63 = Eigen::Matrix<double, 6, 3>;
		using SpMat = Eigen::SparseMatrix<double>;

		bool hasFreeDof(const BodyDofs& b) { return b.invMass.squaredNorm() > 0 || b.invInertia.squaredNorm() > 0; }

		// A body's unknowns.  Blocked axes keep their velocity: their rows of the impulse map are masked and
		// their (decoupled) mass set to 1, so that M⁻¹ H r here equals the NLGS's invMass/invInertia update.
		struct Slot {
			int  body;
			Mat6 M;
			Vec6 mask;
			Vec6 vFree;
		};

		struct PointData {
			int    sa, sb; // slots of the point's bodies (-1: no free DOF)
			Mat63  Ga, Gb; // generalised impulse on each body per unit local impulse; u = Gaᵀ V_a + Gbᵀ V_b + const
			double rho;
			int    block;  // block of the slot pair in the lower triangle (-1: one slot only)
			bool   bBelow; // the block is (sb, sa), else (sa, sb)
			Vec3   p;      // projection P_K(z) at the current velocities
			Mat3   K;      // ρ ∂P_K(z)
		};

		Vec6 velocityOf(const BodyDofs& b)
		{
			Vec6 v;
			v << b.v, b.w;
			return v;
		}

		// ρ times the generalised Jacobian of the projection on the box × disk, at z.
		Mat3 projectionJacobian(const Vec3& z, const Caps& caps, double rho)
		{
			Mat3 J = Mat3::Zero();
			if (z[0] > -caps.tension) J(0, 0) = rho;
			const Vec2   zt = z.tail<2>();
			const double t  = zt.norm();
			if (t <= caps.shear) J.block<2, 2>(1, 1).setIdentity();
			else if (caps.shear > 0) {
				const Vec2 d = zt / t;
				J.block<2, 2>(1, 1) = (caps.shear / t) * (Eigen::Matrix2d::Identity() - d * d.transpose());
			}
			J.block<2, 2>(1, 1) *= rho;
			return J;
		}
	}

	struct ProximalNewton::Workspace {
		std::vector<Slot>               slots;
		std::vector<int>                slotOf;
		std::vector<PointData>          pd;
		std::vector<std::pair<int, int>> blocks;   // (row slot, column slot), row >= column; diagonal blocks first
		std::vector<std::array<int, 6>> blockPos; // per block: position in A's values of each column's first entry
		SpMat                           A;
		Eigen::SimplicialLDLT<SpMat, Eigen::Lower> ldlt;
		bool                            factorized = false;
		std::vector<int>                lastBodies; // the slots' bodies and the blocks the factorisation is for
		std::vector<std::pair<int, int>> lastBlocks;
		Eigen::VectorXd                 F;        // gradient of Φ at the current velocities

		int n() const { return int(6 * slots.size()); }

		void setUp(const std::vector<BodyDofs>& bodies, const std::vector<Point>& points, const NewtonSettings& set)
		{
			slots.clear();
			slotOf.assign(bodies.size(), -1);
			auto slotFor = [&](int id) {
				if (slotOf[id] >= 0 || !hasFreeDof(bodies[id])) return slotOf[id];
				const BodyDofs& b = bodies[id];
				Slot            s;
				s.body = id;
				Mat6 Minv = Mat6::Zero();
				Minv.diagonal().head<3>() = b.invMass;
				Minv.block<3, 3>(3, 3)     = b.invInertia;
				for (int k = 0; k < 6; ++k) {
					const bool free = k < 3 ? b.invMass[k] > 0 : b.invInertia.row(k - 3).squaredNorm() > 0;
					s.mask[k]       = free ? 1 : 0;
					if (!free) Minv(k, k) = 1;
				}
				s.M = Minv.inverse();
				s.M = 0.5 * (s.M + s.M.transpose());
				s.vFree = velocityOf(b);
				slotOf[id] = int(slots.size());
				slots.push_back(s);
				return slotOf[id];
			};
			pd.resize(points.size());
			for (size_t k = 0; k < points.size(); ++k) {
				const Point& p = points[k];
				PointData&   d = pd[k];
				d.sa           = slotFor(p.a);
				d.sb           = slotFor(p.b);
				d.rho          = set.rho / p.W(0, 0);
				d.Gb << p.frame, skew(p.rb) * p.frame;
				d.Ga << -p.frame, -skew(p.ra) * p.frame;
				if (d.sa >= 0) d.Ga = slots[d.sa].mask.asDiagonal() * d.Ga;
				if (d.sb >= 0) d.Gb = slots[d.sb].mask.asDiagonal() * d.Gb;
			}
			// sparsity pattern: diagonal blocks, then one block per pair of slots sharing a point
			blocks.clear();
			for (size_t s = 0; s < slots.size(); ++s) blocks.push_back({ int(s), int(s) });
			std::map<std::pair<int, int>, int> offDiagonal;
			for (PointData& d : pd) {
				d.block = -1;
				if (d.sa < 0 || d.sb < 0 || d.sa == d.sb) continue;
				d.bBelow             = d.sb > d.sa;
				const auto key       = d.bBelow ? std::make_pair(d.sb, d.sa) : std::make_pair(d.sa, d.sb);
				auto [it, inserted] = offDiagonal.insert({ key, int(blocks.size()) });
				if (inserted) blocks.push_back(key);
				d.block = it->second;
			}
			// same bodies and pairs as the last step: keep its factorisation, a good preconditioner for this one
			F.resize(n());
			std::vector<int> bodiesNow(slots.size());
			for (size_t s = 0; s < slots.size(); ++s) bodiesNow[s] = slots[s].body;
			if (factorized && bodiesNow == lastBodies && blocks == lastBlocks) return;
			lastBodies = bodiesNow;
			lastBlocks = blocks;
			std::vector<Eigen::Triplet<double>> pattern;
			for (const auto& [i, j] : blocks)
				for (int c = 0; c < 6; ++c)
					for (int r = (i == j ? c : 0); r < 6; ++r) pattern.emplace_back(6 * i + r, 6 * j + c, 0.);
			A.resize(n(), n());
			A.setFromTriplets(pattern.begin(), pattern.end());
			A.makeCompressed();
			blockPos.resize(blocks.size());
			for (size_t b = 0; b < blocks.size(); ++b) {
				const auto [i, j] = blocks[b];
				for (int c = 0; c < 6; ++c) {
					const int  col = 6 * j + c, firstRow = 6 * i + (i == j ? c : 0);
					const int* rows = A.innerIndexPtr() + A.outerIndexPtr()[col];
					const int* end  = A.innerIndexPtr() + A.outerIndexPtr()[col + 1];
					blockPos[b][c]  = int(std::lower_bound(rows, end, firstRow) - A.innerIndexPtr());
				}
			}
			ldlt.analyzePattern(A);
			factorized = false;
		}

		void addBlock(int b, const Mat6& B)
		{
			double*    values = A.valuePtr();
			const bool diag   = blocks[b].first == blocks[b].second;
			for (int c = 0; c < 6; ++c)
				for (int r = (diag ? c : 0); r < 6; ++r) values[blockPos[b][c] + r - (diag ? c : 0)] += B(r, c);
		}

		void assemble()
		{
			std::fill(A.valuePtr(), A.valuePtr() + A.nonZeros(), 0.);
			for (size_t s = 0; s < slots.size(); ++s) addBlock(int(s), slots[s].M);
			for (const PointData& d : pd) {
				const Mat63 KGa = d.Ga * d.K, KGb = d.Gb * d.K; // K symmetric
				if (d.sa >= 0) addBlock(d.sa, KGa * d.Ga.transpose());
				if (d.sb >= 0) addBlock(d.sb, KGb * d.Gb.transpose());
				if (d.block >= 0) addBlock(d.block, d.bBelow ? Mat6(KGb * d.Ga.transpose()) : Mat6(KGa * d.Gb.transpose()));
			}
		}

		Eigen::VectorXd multiply(const Eigen::VectorXd& x) const
		{
			Eigen::VectorXd y(n());
			for (size_t s = 0; s < slots.size(); ++s) y.segment<6>(6 * s) = slots[s].M * x.segment<6>(6 * s);
			for (const PointData& d : pd) {
				Vec3 u = Vec3::Zero();
				if (d.sa >= 0) u += d.Ga.transpose() * x.segment<6>(6 * d.sa);
				if (d.sb >= 0) u += d.Gb.transpose() * x.segment<6>(6 * d.sb);
				const Vec3 w = d.K * u;
				if (d.sa >= 0) y.segment<6>(6 * d.sa) += d.Ga * w;
				if (d.sb >= 0) y.segment<6>(6 * d.sb) += d.Gb * w;
			}
			return y;
		}

		// Relative velocity changes at the points caused by body velocity changes x: Σ_α |H_αᵀ x|².
		double pointVelocityChange(const Eigen::VectorXd& x) const
		{
			double sum = 0;
			for (const PointData& d : pd) {
				Vec3 u = Vec3::Zero();
				if (d.sa >= 0) u += d.Ga.transpose() * x.segment<6>(6 * d.sa);
				if (d.sb >= 0) u += d.Gb.transpose() * x.segment<6>(6 * d.sb);
				sum += u.squaredNorm();
			}
			return sum;
		}

		// At the bodies' current velocities: each point's projection P_K(z) and ρ ∂P_K(z), and F = ∇Φ.  (The
		// line search needs Φ's slope F·δ only, not Φ itself.)
		void evaluate(const std::vector<BodyDofs>& bodies, const std::vector<Point>& points)
		{
			for (size_t s = 0; s < slots.size(); ++s)
				F.segment<6>(6 * s) = slots[s].M * (velocityOf(bodies[slots[s].body]) - slots[s].vFree);
			for (size_t k = 0; k < points.size(); ++k) {
				const Point& p    = points[k];
				PointData&   d    = pd[k];
				const Vec3   z    = p.r - d.rho * (localVelocity(bodies, p) + p.shift);
				const Caps   caps = capsOf(p, p.r[0]);
				d.p               = projectOnCaps(z, caps);
				d.K               = projectionJacobian(z, caps, d.rho);
				if (d.sa >= 0) F.segment<6>(6 * d.sa) -= d.Ga * d.p;
				if (d.sb >= 0) F.segment<6>(6 * d.sb) -= d.Gb * d.p;
			}
		}

		void setVelocities(std::vector<BodyDofs>& bodies, const Eigen::VectorXd& V) const
		{
			for (size_t s = 0; s < slots.size(); ++s) {
				bodies[slots[s].body].v = V.segment<3>(6 * s);
				bodies[slots[s].body].w = V.segment<3>(6 * s + 3);
			}
		}

		Eigen::VectorXd velocities(const std::vector<BodyDofs>& bodies) const
		{
			Eigen::VectorXd V(n());
			for (size_t s = 0; s < slots.size(); ++s) V.segment<6>(6 * s) = velocityOf(bodies[slots[s].body]);
			return V;
		}

		void factorize(Report& rep)
		{
			assemble();
			ldlt.factorize(A);
			factorized = ldlt.info() == Eigen::Success;
			++rep.factorizations;
		}

		// Solves (Hessian) x = rhs: CG preconditioned by the last factorisation, renewed when CG is slow.
		Eigen::VectorXd solveNewtonSystem(const Eigen::VectorXd& rhs, int maxCg, Report& rep)
		{
			if (factorized) {
				Eigen::VectorXd x = Eigen::VectorXd::Zero(n()), r = rhs, z = ldlt.solve(r), p = z;
				double          rz = r.dot(z);
				const double    target = 1e-14 * rz; // relative, in the preconditioner's (unit-consistent) norm
				for (int it = 0; it < maxCg && rz > target; ++it) {
					++rep.linearIterations;
					const Eigen::VectorXd Ap = multiply(p);
					const double          pAp = p.dot(Ap);
					if (!(pAp > 0)) break;
					const double alpha = rz / pAp;
					x += alpha * p;
					r -= alpha * Ap;
					z                = ldlt.solve(r);
					const double rz1 = r.dot(z);
					p                = z + (rz1 / rz) * p;
					rz               = rz1;
				}
				if (rz <= target) return x;
			}
			factorize(rep);
			if (!factorized) return Eigen::VectorXd::Zero(n());
			return ldlt.solve(rhs);
		}
	};

	ProximalNewton::ProximalNewton() : ws(new Workspace) {}
	ProximalNewton::~ProximalNewton() = default;

	Report ProximalNewton::solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const NewtonSettings& set)
	{
		Report                      rep;
		const std::vector<BodyDofs> free = bodies;
		applyAllImpulses(bodies, free, points);
		if (points.empty()) return rep;
		Workspace& w = *ws;
		w.setUp(free, points, set);
		const double denominator = referenceSquared(points, set.velocityFloor);
		auto residualAt = [&](double rhoScale) {
			const double sum = squaredLawResidual(bodies, points, rhoScale);
			rep.updates += long(points.size());
			return denominator > 0 ? std::sqrt(sum / denominator) : std::sqrt(sum);
		};
		// The test accepts at testRho; the divergence guard watches the residual at the iteration's own ρ, the measure the
		// proximal iteration decreases: NLGS's measure jumps as points move between cap and interior, and taken as the
		// guard too it gave up 7 times on 117 replayed hand-overs and left 4 of them unsolved, against 3 and 1
		// (docs/benchmarks.md, "Newton's proximal step, and what its test accepts").
		auto guarded = [&]() { return set.testRho == set.rho ? rep.residual : residualAt(set.rho); };
		rep.residual = residualAt(set.testRho);
		if (rep.residual <= set.tolerance) return rep; // the warm start solves the step
		rep.converged        = false;
		double       best    = guarded();
		const double smallDu = 1e-2 * set.tolerance * set.tolerance * denominator; // inner stop, on Σ|Δu|²
		while (rep.sweeps < set.maxIterations) {
			++rep.outer;
			// Newton on the proximal subproblem at r^k = the points' current impulses
			w.evaluate(bodies, points);
			rep.updates += long(points.size());
			for (int inner = 0; inner < set.maxInner && rep.sweeps < set.maxIterations; ++inner) {
				++rep.sweeps;
				const Eigen::VectorXd delta = w.solveNewtonSystem(-w.F, set.maxCg, rep);
				const double          slope = w.F.dot(delta);
				if (!(slope < 0)) break; // no descent left: the subproblem is solved to round-off
				const double          du2 = w.pointVelocityChange(delta);
				const Eigen::VectorXd V0  = w.velocities(bodies);
				// Φ is convex along δ: find t in (0, 1] where its slope F(V0 + tδ)·δ vanishes (regula falsi,
				// Illinois variant), or take the full step when the slope is still negative there.  An exact line
				// search matters: Φ is piecewise quadratic with curvatures ρ apart, where backtracking crawls.
				auto slopeAt = [&](double t) {
					w.setVelocities(bodies, V0 + t * delta);
					w.evaluate(bodies, points);
					rep.updates += long(points.size());
					return w.F.dot(delta);
				};
				double t = 1, g1 = slopeAt(1);
				if (g1 > 0) {
					double lo = 0, glo = slope, hi = 1, ghi = g1;
					int    side = 0;
					for (int ls = 0; ls < 30; ++ls) {
						t              = (lo * ghi - hi * glo) / (ghi - glo);
						const double g = slopeAt(t);
						if (std::abs(g) <= 0.1 * std::abs(slope)) break;
						if (g < 0) {
							lo  = t;
							glo = g;
							if (side == -1) ghi *= 0.5;
							side = -1;
						} else {
							hi  = t;
							ghi = g;
							if (side == 1) glo *= 0.5;
							side = 1;
						}
					}
				}
				if (t * t * du2 <= smallDu) break;
			}
			// proximal update, then velocities exactly from the impulses
			for (size_t k = 0; k < points.size(); ++k) points[k].r = w.pd[k].p;
			applyAllImpulses(bodies, free, points);
			rep.residual = residualAt(set.testRho);
			if (rep.residual <= set.tolerance) {
				rep.converged = true;
				break;
			}
			// an inexact inner solve can make the proximal update diverge: give up early (the caller falls back)
			const double guard = guarded();
			best               = std::min(best, guard);
			if (guard > 100 * best || !std::isfinite(rep.residual)) break;
		}
		return rep;
	}

} // namespace solver
} // namespace bcm
