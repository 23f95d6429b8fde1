// One step's contact problem written to a file and read back, bit for bit: the hard steps of a real impact
// (MoreauJeanSolver.dumpFile) become inputs that solvers can be developed and timed on without YADE
// (build/bcm_solve_problem).  Pure C++; a text file with every number in hexadecimal floating point.
#pragma once
#include "Nlgs.hpp"
#include <string>
#include <vector>

namespace bcm {
namespace solver {

	struct Problem {
		std::vector<BodyDofs> bodies; // free velocities
		std::vector<Point>    points; // warm-start impulses; W, Winv and the cohesive operator recomputed on reading
		Settings              settings; // the NLGS settings of the step (one domain: domains are not kept)
		long                  step = -1; // the scene's iteration, for reference
	};

	// Throws std::runtime_error naming the file if it cannot be written.
	void writeProblem(const std::string& path, const Problem& problem);
	// Throws std::runtime_error naming the file and what is wrong with it.
	Problem readProblem(const std::string& path);

} // namespace solver
} // namespace bcm
