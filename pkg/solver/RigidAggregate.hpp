// A set of bodies moving as one rigid body (an intact fragment after its fracture has ended): its mass
// properties, and the rigid motion that carries the members' momentum.  Pure C++.
#pragma once
#include "ContactProblem.hpp"
#include <vector>

namespace bcm {
namespace solver {

	struct Member {
		double mass;
		Vec3   position; // centre of mass (world)
		Mat3   inertia;  // about its centre of mass, world frame
	};

	struct Twist {
		Vec3 v, w; // velocity of the reference point (a body's centre) and angular velocity
	};

	struct RigidAggregate {
		double mass = 0;
		Vec3   centre  = Vec3::Zero(); // of mass
		Mat3   inertia = Mat3::Zero(); // about the centre, world frame
	};

	// Mass, centre of mass and inertia of the members taken together (parallel-axis theorem).
	RigidAggregate combine(const std::vector<Member>& members);

	// The rigid motion with the members' linear momentum and angular momentum about the centre: the
	// projection of their velocities on rigid motions in the kinetic-energy metric.  It keeps the momentum,
	// and the kinetic energy it loses is kineticEnergy(members, velocities) - kineticEnergy(aggregate, result) >= 0.
	Twist rigidMotion(const RigidAggregate& aggregate, const std::vector<Member>& members, const std::vector<Twist>& velocities);

	// Velocity of a member (its centre) in the aggregate's rigid motion.
	inline Twist memberMotion(const RigidAggregate& aggregate, const Twist& motion, const Vec3& position)
	{
		return { motion.v + motion.w.cross(position - aggregate.centre), motion.w };
	}

	double kineticEnergy(const RigidAggregate& aggregate, const Twist& motion);
	double kineticEnergy(const std::vector<Member>& members, const std::vector<Twist>& velocities);

} // namespace solver
} // namespace bcm
