// A step's contact problem split into its independent parts: groups of points joined through the moving bodies they act
// on (a fixed body, such as the plane, joins nothing).  Two particles of an assembly, or two fragments that no longer
// touch, are two parts; solved together, every sweep visits both and the step stops only when the sum of their
// measures does, so that one part's hard step costs sweeps over all of them and a part's result depends on what else
// is in the scene.  Solved part by part, each stops at its own tolerance, and a part's solution is the one it would
// have alone, to the bit.  Pure C++ (see ContactProblem.hpp).
#pragma once
#include "Nlgs.hpp"
#include <functional>
#include <vector>

namespace bcm {
namespace solver {

	// One part: its points (indices into the problem's points, ascending) and the bodies they act on (ascending, fixed
	// ones included).
	struct Part {
		std::vector<size_t> points;
		std::vector<size_t> bodies;
	};

	// The problem's parts, in the order of their first point.
	std::vector<Part> independentParts(const std::vector<Point>& points, const std::vector<BodyDofs>& bodies);

	// Solves one problem: the bodies' velocities in (free), out (solved); the points' impulses in (warm start), out.
	using ProblemSolver = std::function<Report(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings)>;

	// The parts solveByParts solved, kept so that a part posed again unchanged is not solved again: the caller solves a
	// step once more when a rigid fragment's check refuses it (MoreauJeanSolver.rigidIntact), and there every other part
	// (another particle, another fragment) is the same problem as before.  A part is reused when its bodies, points and
	// sweep order are equal, field by field, to a kept part's: its solution then is the kept one, to the bit.
	struct SolvedParts {
		struct Entry {
			std::vector<BodyDofs> bodiesIn, bodiesOut;
			std::vector<Point>    pointsIn, pointsOut;
			std::vector<size_t>   order;
			Report                report;
		};
		std::vector<Entry> entries;
		long               reused = 0; // parts taken from entries instead of solved
	};

	// Solves the problem part by part with `solvePart`, each part as a problem of its own: its bodies and points copied
	// out in their stored order (its points' body indices into its own bodies), the settings' base order restricted to
	// it, then its bodies' velocities and its points copied back: the part's problem exactly as it would be posed alone.
	// A problem of one part is given to solvePart as it is.  Settings with domains (> 1) are not split: their slabs are
	// the whole problem's.  With settings.threads > 1 the parts are solved side by side on that many threads (the
	// largest first; solvePart must then be safe to call concurrently on different parts): each part's solve reads and
	// writes its own copies only, so the results are the same bits on any number of threads.  The reports merged: sweeps
	// and history those of the part that took the most sweeps (the step's longest solve), the rest by addCounts,
	// Report::parts the number of parts; a part reused from `kept` counts no sweeps and no updates.  With `kept`, the
	// parts solved are added to it.
	Report solveByParts(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings, const ProblemSolver& solvePart,
	                    SolvedParts* kept = nullptr);

} // namespace solver
} // namespace bcm
