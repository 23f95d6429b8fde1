// Solves a contact problem written by MoreauJeanSolver.dumpFile with NLGS, and prints one JSON line: sweeps,
// convergence, the laws' residual of the warm start (before any sweep), time, ns per point update.  For developing and
// timing solvers on the hard steps of a real impact:
//     build/bcm_solve_problem FILE [tolerance=1e-4] [measure=velocity|impulse|residual|velocityOrResidual]
//                             [maxSweeps=N] [anderson=N] [andersonRestart=G] [sweepLayoutAfter=N] [residualEvery=N] [compressionPasses=N] [velocityFloor=V]
//                             [order=forward|alternating|random] [relaxation=W] [paired=0|1] [prefetchAbove=N] [kernels=best|baseline] [parts=0|1] [history=0|1] [repeat=N]
// Settings not given are the step's own; parts=1 (default, as MoreauJeanSolver.independentParts) solves the problem's
// independent parts one after the other, parts=0 all of it as one.
#include "solver/IndependentParts.hpp"
#include "solver/Nlgs.hpp"
#include "solver/ProblemFile.hpp"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <type_traits>

using namespace bcm::solver;

namespace {
	// key=value's value as a number; a value that is not one (trailing characters, or an integer beyond int) is named
	// in the error
	template <class T> T numberOf(const std::string& key, const std::string& value)
	{
		size_t used = 0;
		try {
			if constexpr (std::is_integral<T>::value) {
				const long x = std::stol(value, &used);
				if (used == value.size() && x >= std::numeric_limits<T>::min() && x <= std::numeric_limits<T>::max()) return T(x);
			} else {
				const T x = T(std::stod(value, &used));
				if (used == value.size()) return x;
			}
		} catch (const std::exception&) {
		}
		if constexpr (std::is_integral<T>::value)
			throw std::invalid_argument(key + "=" + value + ": not an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", "
			                            + std::to_string(std::numeric_limits<T>::max()) + "]");
		throw std::invalid_argument(key + "=" + value + ": not a number");
	}
}

// FNV-1a over the bits of the solution (impulses, then velocities): equal exactly when a solver variant reproduces it
// to the last bit
static std::uint64_t fingerprint(const std::vector<BodyDofs>& bodies, const std::vector<Point>& points)
{
	std::uint64_t hash = 1469598103934665603ull;
	auto          add  = [&](double x) {
                std::uint64_t bits;
                std::memcpy(&bits, &x, sizeof bits);
                for (int k = 0; k < 8; ++k) hash = (hash ^ ((bits >> (8 * k)) & 0xff)) * 1099511628211ull;
	};
	for (const Point& p : points)
		for (int k = 0; k < 3; ++k) add(p.r[k]);
	for (const BodyDofs& b : bodies)
		for (int k = 0; k < 3; ++k) {
			add(b.v[k]);
			add(b.w[k]);
		}
	return hash;
}

// Domains for a replay: the file keeps no positions, so the moving bodies are stacked by the mean place of their points in
// the sweep's base order (from the supports up, as the engine sorts them) and cut as the engine cuts them (slabsByHeight).
void assignSlabs(const Problem& problem, Settings& settings)
{
	const std::vector<double>  weight = slabWeights(problem.points, problem.bodies);
	std::vector<double>        place(problem.bodies.size(), 0);
	std::vector<size_t> order = settings.baseOrder; // the sweep's order; empty: as stored
	if (order.size() != problem.points.size()) {
		order.resize(problem.points.size());
		std::iota(order.begin(), order.end(), 0);
	}
	for (size_t k = 0; k < order.size(); ++k)
		for (int body : { problem.points[order[k]].a, problem.points[order[k]].b }) place[size_t(body)] += double(k);
	for (size_t i = 0; i < problem.bodies.size(); ++i)
		if (weight[i] > 0) place[i] /= 2 * weight[i]; // a body's points' mean place
	settings.bodyDomain = slabsByHeight(place, weight, settings.domains);
}

int main(int argc, char** argv)
{
	if (argc < 2) {
		std::fprintf(stderr, "usage: %s FILE [tolerance=X] [measure=M] [maxSweeps=N] [anderson=N] [andersonRestart=G] [sweepLayoutAfter=N] [residualEvery=N] [compressionPasses=N] [velocityFloor=V] [order=forward|alternating|random] [relaxation=W] [paired=0|1] [prefetchAbove=N] [kernels=best|baseline] [domains=N] [threads=N] [parts=0|1] [history=0|1] [repeat=N]\n", argv[0]);
		return 2;
	}
	try {
		const Problem problem  = readProblem(argv[1]);
		Settings      settings = problem.settings;
		int           repeat   = 1;
		bool          byParts  = true;
		const std::map<std::string, Measure> measures { { "velocity", Measure::Velocity }, { "impulse", Measure::Impulse }, { "residual", Measure::Residual }, { "velocityOrResidual", Measure::VelocityOrResidual } };
		const std::map<std::string, SweepOrder> orders { { "forward", SweepOrder::Forward }, { "alternating", SweepOrder::Alternating }, { "random", SweepOrder::Random } };
		for (int k = 2; k < argc; ++k) {
			const std::string arg = argv[k];
			const size_t      eq  = arg.find('=');
			const std::string key = arg.substr(0, eq), value = eq == std::string::npos ? "" : arg.substr(eq + 1);
			if (key == "tolerance") settings.tolerance = numberOf<double>(key, value);
			else if (key == "measure" && measures.count(value)) settings.measure = measures.at(value);
			else if (key == "maxSweeps") settings.maxSweeps = numberOf<int>(key, value);
			else if (key == "anderson") settings.andersonDepth = numberOf<int>(key, value);
			else if (key == "andersonRestart") settings.andersonRestart = numberOf<double>(key, value);
			else if (key == "sweepLayoutAfter") settings.sweepLayoutAfter = numberOf<int>(key, value);
			else if (key == "residualEvery") settings.residualEvery = numberOf<int>(key, value);
			else if (key == "compressionPasses") settings.compressionPasses = numberOf<int>(key, value);
			else if (key == "velocityFloor") settings.velocityFloor = numberOf<double>(key, value);
			else if (key == "order" && orders.count(value)) settings.order = orders.at(value);
			else if (key == "relaxation") settings.relaxation = numberOf<double>(key, value);
			else if (key == "paired") settings.pairedUpdates = numberOf<int>(key, value) != 0;
			else if (key == "prefetchAbove") settings.prefetchAbove = numberOf<long>(key, value);
			else if (key == "kernels") {
				if (value != "best" && value != "baseline") throw std::invalid_argument("kernels=" + value + ": must be best or baseline");
				settings.vectorKernels = value == "best" ? VectorKernels::Best : VectorKernels::Baseline;
			}
			else if (key == "history") settings.recordHistory = numberOf<int>(key, value) != 0;
			else if (key == "parts") byParts = numberOf<int>(key, value) != 0;
			else if (key == "repeat") repeat = std::max(1, numberOf<int>(key, value));
			else if (key == "domains") settings.domains = std::max(1, numberOf<int>(key, value));
			else if (key == "threads") settings.threads = std::max(1, numberOf<int>(key, value));
			else throw std::invalid_argument("unknown or bad argument '" + arg + "' (tolerance, measure, maxSweeps, anderson, andersonRestart, sweepLayoutAfter, residualEvery, compressionPasses, velocityFloor, order, relaxation, paired, prefetchAbove, kernels, domains, threads, parts, history, repeat)");
		}
		if (settings.domains > 1) assignSlabs(problem, settings);
		Report                rep;
		double                seconds = 0;
		std::vector<BodyDofs> bodies = problem.bodies;
		std::vector<Point>    points = problem.points;
		// the laws' residual at the warm start, before any sweep, in the units of the solver's measure (how far from
		// solved the last step's impulses leave this one)
		applyAllImpulses(bodies, problem.bodies, points);
		const double startResidual = std::sqrt(squaredLawResidual(bodies, points, 1) / std::max(referenceSquared(points, settings.velocityFloor), 1e-300));
		for (int k = 0; k < repeat; ++k) {
			bodies        = problem.bodies;
			points        = problem.points;
			const auto t0 = std::chrono::steady_clock::now();
			rep           = byParts ? solveByParts(bodies, points, settings, solve) : solve(bodies, points, settings);
			seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
		}
		seconds /= repeat;
		std::printf("{\"step\": %ld, \"points\": %zu, \"bodies\": %zu, \"sweeps\": %d, \"converged\": %s, \"residual\": %.6g, \"start_law_residual\": %.6g, \"seconds\": %.6g, \"ns_per_update\": %.1f, \"parts\": %d, \"solution\": \"%016llx\"}\n",
		            problem.step, problem.points.size(), problem.bodies.size(), rep.sweeps, rep.converged ? "true" : "false", rep.residual, startResidual, seconds,
		            rep.updates > 0 ? 1e9 * seconds / double(rep.updates) : 0., rep.parts, static_cast<unsigned long long>(fingerprint(bodies, points)));
		if (settings.recordHistory) { // the measure after each sweep, and the laws' residual where it was tested (else -1)
			std::printf("{\"history\": [");
			for (size_t k = 0; k < rep.history.size(); ++k) std::printf("%s%.4g", k ? ", " : "", rep.history[k]);
			std::printf("], \"law_history\": [");
			for (size_t k = 0; k < rep.lawHistory.size(); ++k) std::printf("%s%.4g", k ? ", " : "", rep.lawHistory[k]);
			std::printf("]}\n");
		}
	} catch (const std::exception& e) {
		std::fprintf(stderr, "bcm_solve_problem: %s\n", e.what());
		return 1;
	}
	return 0;
}
