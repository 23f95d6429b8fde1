// Which fragments move as one rigid body in the next step (MoreauJeanSolver.rigidAfter, rigidIntact): the policy,
// kept apart from the stepping that carries it out and checks it (MoreauJeanSolver.cpp).
#include "CellContactGeom.hpp"
#include "CellContactPhys.hpp"
#include "MoreauJeanSolver.hpp"
#include "common/DisjointSets.hpp"
#include "law/InterfaceLaw.hpp"
#include <core/Body.hpp>
#include <core/BodyContainer.hpp>
#include <core/Interaction.hpp>
#include <core/InteractionContainer.hpp>
#include <core/Scene.hpp>
#include <algorithm>
#include <map>

namespace yade {

void MoreauJeanSolver::chooseRigidFragments()
{
	const size_t nb = scene->bodies->size();
	rigidOf.assign(nb, -1);
	rigidIsChecked.clear();
	if (fragmentOf.size() != nb) return;
	if (rigidAfter > 0) chooseQuietFragments();
	if (rigidIntact) chooseIntactFragments();
}

void MoreauJeanSolver::chooseIntactFragments()
{
	const size_t nb     = scene->bodies->size();
	const int    labels = fragmentOf.empty() ? 0 : *std::max_element(fragmentOf.begin(), fragmentOf.end()) + 1;
	std::vector<std::vector<int>> members(static_cast<size_t>(labels));
	std::vector<char>             eligible(size_t(labels), 1);
	for (const auto& b : *scene->bodies) {
		if (!b || size_t(b->id) >= nb || fragmentOf[b->id] < 0) continue;
		const size_t f = size_t(fragmentOf[b->id]);
		members[f].push_back(b->id);
		eligible[f] &= rigidOf[b->id] < 0 && b->isDynamic() && b->state->blockedDOFs == 0 && b->state->mass > 0;
	}
	if (refusedFragments.size() > 256) // fragments that have since broken up or joined others
		for (auto it = refusedFragments.begin(); it != refusedFragments.end();)
			it = it->second.next <= scene->iter ? refusedFragments.erase(it) : std::next(it);
	for (size_t f = 0; f < size_t(labels); ++f) { // refused lately: not before its next try
		const auto retry = refusedFragments.find(members[f]);
		if (retry != refusedFragments.end() && retry->second.next > scene->iter + 1) eligible[f] = 0;
	}
	// the components a rigid motion leaves to be solved for: a normal not opened, a tangent not slipped (reversible
	// reading; all of them in the plastic one); fewer than the members' 6(n - 1) degrees of freedom cannot hold them
	std::vector<long> unknowns(size_t(labels), 0);
	// A rigid motion keeps each intact point where its law has it (stuck, or opened or slipped and carrying its cap),
	// so only the caps are left to check; and a crack inside (a failed interface: the cells of one fragment touch
	// nowhere else) carries nothing then, which its law admits at u = 0 (the check sees to restitution).  Not
	// eligible: an interface that would fail at once, or one with failed points (per-point failure).
	for (const auto& I : *scene->interactions) {
		const auto* phys = asBondedInterfacePhys(static_cast<const IPhys*>(I->phys.get()));
		if (!I->isReal() || !phys) continue;
		const Body::id_t a = I->getId1(), b = I->getId2();
		if (size_t(std::max(a, b)) >= nb || fragmentOf[a] < 0 || fragmentOf[a] != fragmentOf[b]) continue;
		if (phys->failed) continue;
		bool holds = phys->Gfn > 0 && phys->Gft > 0; // (with no fracture energy it fails at its first decision)
		for (size_t k = 0; holds && k < phys->failedPoints.size(); ++k) holds = !phys->failedPoints[k];
		if (!holds) eligible[size_t(fragmentOf[a])] = 0;
		const auto*             geom    = asCellContactGeom(static_cast<const IGeom*>(I->geom.get()));
		const size_t            points  = geom ? geom->points1.size() : 0;
		const bool              stated  = phys->openings.size() == points && phys->slips.size() == points; // else none has moved yet
		const bcm::law::Reading reading = phys->plastic ? bcm::law::Reading::Plastic : bcm::law::Reading::Reversible;
		for (size_t k = 0; k < points; ++k) {
			bcm::law::CohesivePoint q;
			if (stated) {
				q.opening = phys->openings[k];
				q.slip    = phys->slips[k];
			}
			unknowns[size_t(fragmentOf[a])] += !bcm::law::normalHeld(q, reading) + 2 * !bcm::law::tangentHeld(q, reading);
		}
	}
	for (size_t f = 0; f < size_t(labels); ++f) eligible[f] &= unknowns[f] >= 6 * (long(members[f].size()) - 1);
	std::vector<int> rank(size_t(labels), -1);
	for (size_t f = 0; f < size_t(labels); ++f)
		if (eligible[f] && members[f].size() >= 2) {
			rank[f] = int(rigidIsChecked.size());
			rigidIsChecked.push_back(1);
		}
	for (size_t id = 0; id < nb; ++id)
		if (fragmentOf[id] >= 0 && rank[size_t(fragmentOf[id])] >= 0) rigidOf[id] = rank[size_t(fragmentOf[id])];
}

void MoreauJeanSolver::chooseQuietFragments()
{
	const size_t nb = scene->bodies->size();
	const int               labels = fragmentOf.empty() ? 0 : *std::max_element(fragmentOf.begin(), fragmentOf.end()) + 1;
	std::vector<int>        cells(size_t(labels), 0), latest(size_t(labels), -1), latestWake(size_t(labels), -1);
	std::vector<char>       movable(size_t(labels), 1);
	const Real              h = scene->dt;
	// A contact to a body outside the fragment (a cell of another one, a plane) touching within the next step at a
	// relative speed above rigidWakeSpeed (the tangential part counts too: a spinning fragment landing fails in shear).
	const auto closingFast = [&](const Interaction& I, const CellContactGeom& geom) {
		const State &s1 = *(*scene->bodies)[I.getId1()]->state, &s2 = *(*scene->bodies)[I.getId2()]->state;
		for (size_t k = 0; k < geom.points1.size(); ++k) {
			const Vector3r v1 = s1.vel + s1.angVel.cross(geom.points1[k] - s1.pos), v2 = s2.vel + s2.angVel.cross(geom.points2[k] - s2.pos);
			const Real     un = (v2 - v1).dot(geom.normal); // < 0: approaching
			if ((v2 - v1).norm() > rigidWakeSpeed && geom.gap(k) + 2 * h * un <= 0) return true;
		}
		return false;
	};
	if (rigidWakeRestarts) { // this step's wakes, then every fragment's last one
		if (lastWakeIter.size() != nb) lastWakeIter.assign(nb, -1);
		std::vector<char> woken(size_t(labels), 0);
		for (const auto& I : *scene->interactions) {
			const auto* geom = asCellContactGeom(static_cast<const IGeom*>(I->geom.get()));
			if (!I->isReal() || !geom || geom->points1.empty()) continue;
			const Body::id_t a = I->getId1(), b = I->getId2();
			if (size_t(std::max(a, b)) >= nb || fragmentOf[a] == fragmentOf[b] || !closingFast(*I, *geom)) continue;
			if (fragmentOf[a] >= 0) woken[size_t(fragmentOf[a])] = 1;
			if (fragmentOf[b] >= 0) woken[size_t(fragmentOf[b])] = 1;
		}
		for (size_t id = 0; id < nb; ++id)
			if (fragmentOf[id] >= 0 && woken[size_t(fragmentOf[id])]) lastWakeIter[id] = int(scene->iter);
	}
	for (const auto& b : *scene->bodies) {
		if (!b || size_t(b->id) >= nb || fragmentOf[b->id] < 0) continue;
		const size_t f = size_t(fragmentOf[b->id]);
		++cells[f];
		latest[f] = std::max(latest[f], lastFailureIter[b->id]);
		if (rigidWakeRestarts) latestWake[f] = std::max(latestWake[f], lastWakeIter[b->id]);
		movable[f] &= b->isDynamic() && b->state->blockedDOFs == 0 && b->state->mass > 0;
	}
	// a cluster of fragments is quiet for long enough only if one of them is (the cluster's last failure is
	// one of theirs): if none is, nothing below can make a fragment rigid
	// a fragment that never failed: free, or counted from the engine's first step (rigidAfterUnbroken)
	const auto quietLongEnough = [&](int last) {
		if (last < 0 && !rigidAfterUnbroken) return false;
		return scene->iter + 1 - (last >= 0 ? long(last) : firstStep) >= rigidAfter;
	};
	if (std::none_of(latest.begin(), latest.end(), quietLongEnough)) return;
	// A cell pinched between two cells of another fragment (contact normals more than 120° apart) is wedged in
	// it: had only that fragment been made rigid, a wedge that does not fit (overlaps on both sides) could only
	// be resolved by driving the cell out at any speed.  The two fragments move as one rigid body, or stay free.
	bcm::DisjointSets clusters(static_cast<size_t>(labels));
	auto              find = [&](int f) { return clusters.find(f); };
	std::map<std::pair<Body::id_t, int>, std::vector<Vector3r>> normals; // (cell, fragment) -> normals towards the cell
	for (const auto& I : *scene->interactions) {
		const auto* geom = asCellContactGeom(static_cast<const IGeom*>(I->geom.get()));
		if (!I->isReal() || !geom || geom->points1.empty()) continue;
		const Body::id_t ids[2] = { I->getId1(), I->getId2() };
		if (size_t(std::max(ids[0], ids[1])) >= nb || fragmentOf[ids[0]] == fragmentOf[ids[1]]) continue;
		for (int side = 0; side < 2; ++side) {
			const Body::id_t member = ids[side], other = ids[1 - side];
			if (fragmentOf[member] < 0 || fragmentOf[other] < 0) continue; // a plane wedges nothing
			const Vector3r towards = side == 0 ? geom->normal : Vector3r(-geom->normal);
			auto&          seen    = normals[std::make_pair(other, fragmentOf[member])];
			for (const Vector3r& n : seen)
				if (n.dot(towards) < -0.5) clusters.unite(fragmentOf[member], fragmentOf[other]);
			seen.push_back(towards);
		}
	}
	std::vector<int>  clusterCells(size_t(labels), 0), clusterLatest(size_t(labels), -1), clusterWake(size_t(labels), -1);
	std::vector<char> clusterMovable(size_t(labels), 1);
	for (int f = 0; f < labels; ++f) {
		const size_t r = size_t(find(f));
		clusterCells[r] += cells[f];
		clusterLatest[r] = std::max(clusterLatest[r], latest[f]);
		clusterWake[r]   = std::max(clusterWake[r], latestWake[f]);
		clusterMovable[r] &= movable[f];
	}
	// A collision can break a fragment that was quiet: one with a contact to a cell outside its cluster or a plane
	// closing fast moves on its own cells then.
	auto clusterOf = [&](Body::id_t id) { return size_t(id) < nb && fragmentOf[id] >= 0 ? find(fragmentOf[id]) : -1; };
	for (const auto& I : *scene->interactions) {
		const auto* geom = asCellContactGeom(static_cast<const IGeom*>(I->geom.get()));
		if (!I->isReal() || !geom || geom->points1.empty()) continue;
		const int c1 = clusterOf(I->getId1()), c2 = clusterOf(I->getId2());
		if (c1 == c2 || (c1 >= 0 && !clusterMovable[c1] && c2 >= 0 && !clusterMovable[c2])) continue;
		if (closingFast(*I, *geom)) {
			if (c1 >= 0) clusterMovable[c1] = 0;
			if (c2 >= 0) clusterMovable[c2] = 0;
		}
	}
	const auto quietSinceWake = [&](int wake) { return wake < 0 || scene->iter + 1 - long(wake) >= rigidAfter; };
	std::vector<int> rank(size_t(labels), -1);
	int              count = 0;
	for (size_t r = 0; r < size_t(labels); ++r) // from the next step on
		if (find(int(r)) == int(r) && clusterCells[r] >= 2 && clusterMovable[r] && quietLongEnough(clusterLatest[r])
		    && quietSinceWake(clusterWake[r]))
			rank[r] = count++;
	for (size_t id = 0; id < nb; ++id)
		if (fragmentOf[id] >= 0) rigidOf[id] = rank[size_t(find(fragmentOf[id]))];
	rigidIsChecked.assign(size_t(count), 0);
}

} // namespace yade
