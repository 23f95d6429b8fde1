#include "ContactProblem.hpp"
#include <algorithm>
#include <cmath>

namespace bcm {
namespace solver {

	void addCounts(Report& into, const Report& part)
	{
		into.converged = into.converged && part.converged;
		into.residual  = std::max(into.residual, part.residual);
		into.updates += part.updates;
		into.outer += part.outer;
		into.factorizations += part.factorizations;
		into.linearIterations += part.linearIterations;
		into.joiningPoints += part.joiningPoints;
		into.andersonRestarts += part.andersonRestarts;
		into.pairedPoints += part.pairedPoints;
	}

	bool computeDelassus(const std::vector<BodyDofs>& bodies, Point& p)
	{
		const BodyDofs &A = bodies[p.a], &B = bodies[p.b];
		const Mat3      Ra = skew(p.ra), Rb = skew(p.rb);
		Mat3            world = Mat3::Zero();
		world.diagonal()      = A.invMass + B.invMass;
		world -= Ra * A.invInertia * Ra + Rb * B.invInertia * Rb;
		p.W    = p.frame.transpose() * world * p.frame;
		p.W    = 0.5 * (p.W + p.W.transpose());
		return prepareLocalSolve(p);
	}

	bool prepareLocalSolve(Point& p)
	{
		if (p.law == Law::Cohesive) { // W nonsingular with W_nn > 0 exactly when its Schur complement is
			p.factorised = law::CohesiveOperator(p.W);
			return p.W(0, 0) > 0 && p.cohesive().schur.inverse.allFinite() && p.cohesive().tangential.inverse.allFinite();
		}
		p.factorised = Mat3(p.W.inverse());
		return p.W(0, 0) > 0 && p.Winv().allFinite();
	}

	void applyAllImpulses(std::vector<BodyDofs>& bodies, const std::vector<BodyDofs>& free, const std::vector<Point>& points)
	{
		bodies = free;
		for (const Point& p : points)
			if (p.r.squaredNorm() > 0) applyImpulse(bodies, p, p.r);
	}

	Vec3 projectOnCaps(const Vec3& z, const Caps& caps)
	{
		Vec3         out(std::max(z[0], -caps.tension), z[1], z[2]);
		const double t = z.tail<2>().norm();
		if (t > caps.shear) out.tail<2>() = caps.shear > 0 ? Vec2(z.tail<2>() * (caps.shear / t)) : Vec2::Zero();
		return out;
	}

	double squaredLawResidual(const std::vector<BodyDofs>& bodies, const Point& p, double rhoScale)
	{
		const Caps caps = capsOf(p, p.r[0]);
		return squaredLawResidual(bodies[p.a], bodies[p.b], p.ra, p.rb, p.frame, p.shift, p.r, rhoScale / p.W(0, 0), caps.tension, caps.shear);
	}

	double referenceSquared(const std::vector<Point>& points, double velocityFloor)
	{
		double sum = 0;
		for (const Point& p : points) sum += p.uRef.squaredNorm() + velocityFloor * velocityFloor;
		return sum;
	}

	double squaredLawResidual(const std::vector<BodyDofs>& bodies, const std::vector<Point>& points, double rhoScale)
	{
		double sum = 0;
		for (const Point& p : points) sum += squaredLawResidual(bodies, p, rhoScale);
		return sum;
	}

} // namespace solver
} // namespace bcm
