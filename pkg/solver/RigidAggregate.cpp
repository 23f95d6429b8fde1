#include "RigidAggregate.hpp"
#include <stdexcept>

namespace bcm {
namespace solver {

	RigidAggregate combine(const std::vector<Member>& members)
	{
		RigidAggregate out;
		for (const Member& m : members) {
			out.mass += m.mass;
			out.centre += m.mass * m.position;
		}
		if (!(out.mass > 0)) throw std::invalid_argument("bcm::solver::combine: a rigid aggregate needs members of positive total mass");
		out.centre /= out.mass;
		for (const Member& m : members) {
			const Vec3 d = m.position - out.centre;
			out.inertia += m.inertia + m.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
		}
		return out;
	}

	Twist rigidMotion(const RigidAggregate& aggregate, const std::vector<Member>& members, const std::vector<Twist>& velocities)
	{
		Vec3 momentum = Vec3::Zero(), angular = Vec3::Zero();
		for (size_t k = 0; k < members.size(); ++k) {
			const Member& m = members[k];
			momentum += m.mass * velocities[k].v;
			angular += m.inertia * velocities[k].w + m.mass * (m.position - aggregate.centre).cross(velocities[k].v);
		}
		return { momentum / aggregate.mass, aggregate.inertia.inverse() * angular };
	}

	double kineticEnergy(const RigidAggregate& aggregate, const Twist& motion)
	{
		return 0.5 * aggregate.mass * motion.v.squaredNorm() + 0.5 * motion.w.dot(aggregate.inertia * motion.w);
	}

	double kineticEnergy(const std::vector<Member>& members, const std::vector<Twist>& velocities)
	{
		double sum = 0;
		for (size_t k = 0; k < members.size(); ++k)
			sum += 0.5 * members[k].mass * velocities[k].v.squaredNorm() + 0.5 * velocities[k].w.dot(members[k].inertia * velocities[k].w);
		return sum;
	}

} // namespace solver
} // namespace bcm
