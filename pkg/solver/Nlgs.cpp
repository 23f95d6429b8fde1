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

	Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings)
	{
		Report rep;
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
		for (int sweep = 0; sweep < settings.maxSweeps; ++sweep) {
			if (settings.order == SweepOrder::Random) std::shuffle(order.begin(), order.end(), rng);
			const bool backward = settings.order == SweepOrder::Alternating && (sweep % 2 == 1);
			double     change = 0, size = 0;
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
			if (settings.measure == Measure::Velocity) size = velocity;
			rep.updates += long(points.size());
			rep.sweeps   = sweep + 1;
			rep.residual = size > 0 ? std::sqrt(change / size) : std::sqrt(change);
			if (rep.residual <= settings.tolerance) {
				rep.converged = true;
				break;
			}
		}
		return rep;
	}

} // namespace solver
} // namespace bcm
