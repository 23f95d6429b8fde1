#include "Nlgs.hpp"
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace bcm {
namespace solver {

	namespace {
		Mat3 cross(const Vec3& r)
		{
			Mat3 m;
			m << 0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0;
			return m;
		}
	}

	Vec3 localVelocity(const std::vector<BodyDofs>& bodies, const Point& p)
	{
		const BodyDofs &A = bodies[p.a], &B = bodies[p.b];
		const Vec3      rel = (B.v + B.w.cross(p.rb)) - (A.v + A.w.cross(p.ra));
		return p.frame.transpose() * rel;
	}

	void computeDelassus(const std::vector<BodyDofs>& bodies, Point& p)
	{
		const BodyDofs &A = bodies[p.a], &B = bodies[p.b];
		const Mat3      Ra = cross(p.ra), Rb = cross(p.rb);
		Mat3            world = Mat3::Zero();
		world.diagonal()      = A.invMass + B.invMass;
		world -= Ra * A.invInertia * Ra + Rb * B.invInertia * Rb;
		p.W    = p.frame.transpose() * world * p.frame;
		p.W    = 0.5 * (p.W + p.W.transpose());
		p.Winv = p.W.inverse();
	}

	void applyImpulse(std::vector<BodyDofs>& bodies, const Point& p, const Vec3& dr)
	{
		const Vec3 P = p.frame * dr;
		BodyDofs & A = bodies[p.a], &B = bodies[p.b];
		A.v -= A.invMass.cwiseProduct(P);
		A.w -= A.invInertia * p.ra.cross(P);
		B.v += B.invMass.cwiseProduct(P);
		B.w += B.invInertia * p.rb.cross(P);
	}

	namespace {
		// One Gauss–Seidel sweep; returns the sweep's convergence measure (numerator, denominator).
		std::pair<double, double> sweepOnce(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const std::vector<size_t>& order, bool backward, const Settings& settings)
		{
			double change = 0, size = 0;
			for (size_t k = 0; k < order.size(); ++k) {
				Point&     p = points[order[backward ? order.size() - 1 - k : k]];
				const Vec3 c = localVelocity(bodies, p) - p.W * p.r + p.shift;
				const Vec3 local = p.law == Law::Cohesive ? law::solveCohesive(p.W, c, p.tensionCap, p.shearCap)
				                                          : law::solveSignoriniCoulomb(p.W, p.Winv, c, p.mu, p.r);
				const Vec3 dr = settings.relaxation * (local - p.r);
				applyImpulse(bodies, p, dr);
				p.r += dr;
				if (settings.measure == Measure::Impulse) {
					change += dr.squaredNorm();
					size += p.r.squaredNorm();
				} else change += (p.W * dr).squaredNorm();
			}
			return { change, size };
		}

		// Anderson acceleration (type II) of the fixed point r = G(r), G one sweep: the next iterate combines
		// the last `depth` sweep results so as to minimise the combined residual G(r) - r.
		class Anderson {
		public:
			explicit Anderson(size_t depth) : depth(depth) {}
			// Given x (impulses before the sweep) and g = G(x), returns the accelerated next iterate.
			Eigen::VectorXd next(const Eigen::VectorXd& x, const Eigen::VectorXd& g)
			{
				const Eigen::VectorXd f = g - x;
				if (hasLast) {
					dF.push_back(f - lastF);
					dG.push_back(g - lastG);
					if (dF.size() > depth) {
						dF.erase(dF.begin());
						dG.erase(dG.begin());
					}
				}
				lastF   = f;
				lastG   = g;
				hasLast = true;
				if (dF.empty()) return g;
				const Eigen::Index m = Eigen::Index(dF.size());
				Eigen::MatrixXd    A(f.size(), m);
				for (Eigen::Index j = 0; j < m; ++j) A.col(j) = dF[j];
				const Eigen::VectorXd gamma = A.colPivHouseholderQr().solve(f);
				if (!gamma.allFinite()) return g;
				Eigen::VectorXd out = g;
				for (Eigen::Index j = 0; j < m; ++j) out -= gamma[j] * dG[j];
				return out;
			}
			void restart()
			{
				dF.clear();
				dG.clear();
				hasLast = false;
			}

		private:
			size_t                       depth;
			std::vector<Eigen::VectorXd> dF, dG;
			Eigen::VectorXd              lastF, lastG;
			bool                         hasLast = false;
		};

		Eigen::VectorXd gather(const std::vector<Point>& points)
		{
			Eigen::VectorXd x(3 * points.size());
			for (size_t k = 0; k < points.size(); ++k) x.segment<3>(3 * k) = points[k].r;
			return x;
		}
	}

	Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings)
	{
		Report rep;
		const std::vector<BodyDofs> free = bodies; // velocities without impulses, to re-apply accelerated ones
		for (const Point& p : points)
			if (p.r.squaredNorm() > 0) applyImpulse(bodies, p, p.r);
		if (points.empty()) return rep;
		std::vector<size_t> order(points.size());
		std::iota(order.begin(), order.end(), 0);
		if (settings.baseOrder.size() == points.size()) order = settings.baseOrder;
		std::mt19937 rng(settings.seed);
		rep.converged   = false;
		double velocity = 0;
		for (const Point& p : points) velocity += p.uRef.squaredNorm() + settings.velocityFloor * settings.velocityFloor;
		Anderson        anderson(size_t(std::max(0, settings.andersonDepth)));
		Eigen::VectorXd x;
		double          lastResidual = 1e300;
		for (int sweep = 0; sweep < settings.maxSweeps; ++sweep) {
			if (settings.order == SweepOrder::Random) std::shuffle(order.begin(), order.end(), rng);
			const bool backward = settings.order == SweepOrder::Alternating && (sweep % 2 == 1);
			if (settings.andersonDepth > 0) x = gather(points);
			auto [change, size] = sweepOnce(bodies, points, order, backward, settings);
			if (settings.measure == Measure::Velocity) size = velocity;
			rep.updates += long(points.size());
			rep.sweeps   = sweep + 1;
			rep.residual = size > 0 ? std::sqrt(change / size) : std::sqrt(change);
			if (rep.residual <= settings.tolerance) {
				rep.converged = true;
				break;
			}
			if (settings.andersonDepth > 0 && sweep + 1 < settings.maxSweeps) { // the last iterate stays a sweep's (feasible)
				// an increasing residual means the combination misleads: start the memory afresh
				if (rep.residual > lastResidual) anderson.restart();
				lastResidual              = rep.residual;
				const Eigen::VectorXd nxt = anderson.next(x, gather(points));
				bodies                    = free;
				for (size_t k = 0; k < points.size(); ++k) {
					points[k].r = nxt.segment<3>(3 * k);
					applyImpulse(bodies, points[k], points[k].r);
				}
			}
		}
		return rep;
	}

} // namespace solver
} // namespace bcm
