#include "ProblemFile.hpp"
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace bcm {
namespace solver {

	namespace {
		constexpr const char* magic   = "bcm-problem";
		constexpr int         version = 3; // 2: the settings line ends with andersonRestart (version 1 files are read with its default); 3: each point ends with its Delassus block (the engine may keep one from an earlier step: MoreauJeanSolver.delassusEvery; older files recompute it)

		template <class M> void put(std::ostream& out, const M& m)
		{
			for (Eigen::Index k = 0; k < m.size(); ++k) out << ' ' << m.data()[k];
		}
		// operator>> does not parse hexadecimal floating point in libstdc++: strtod does
		std::istream& readDouble(std::istream& in, double& x)
		{
			std::string word;
			if (in >> word) {
				char* end = nullptr;
				x         = std::strtod(word.c_str(), &end);
				if (end == word.c_str() || *end) in.setstate(std::ios::failbit);
			}
			return in;
		}
		template <class M> void getAll(std::istream& in, M& m)
		{
			for (Eigen::Index k = 0; k < m.size(); ++k) readDouble(in, m.data()[k]);
		}
	}

	void writeProblem(const std::string& path, const Problem& problem)
	{
		std::ofstream out(path);
		if (!out) throw std::runtime_error("writeProblem: cannot write " + path);
		out << std::hexfloat;
		const Settings& s = problem.settings;
		out << magic << ' ' << version << " step " << problem.step << '\n';
		out << "settings " << s.tolerance << ' ' << int(s.measure) << ' ' << s.velocityFloor << ' ' << s.maxSweeps << ' ' << int(s.order) << ' '
		    << s.relaxation << ' ' << s.seed << ' ' << s.andersonDepth << ' ' << s.checkEvery << ' ' << s.residualEvery << ' ' << s.andersonRestart << '\n';
		out << "bodies " << problem.bodies.size() << '\n';
		for (const BodyDofs& b : problem.bodies) {
			put(out, b.v);
			put(out, b.w);
			put(out, b.invMass);
			put(out, b.invInertia);
			out << ' ' << int(b.fixed) << '\n';
		}
		out << "points " << problem.points.size() << '\n';
		for (const Point& p : problem.points) {
			out << p.a << ' ' << p.b << ' ' << int(p.law);
			put(out, p.ra);
			put(out, p.rb);
			put(out, p.frame);
			put(out, p.shift);
			put(out, p.r);
			put(out, p.uRef);
			out << ' ' << p.mu << ' ' << p.tensionCap << ' ' << p.shearCap;
			put(out, p.W);
			out << '\n';
		}
		out << "order " << s.baseOrder.size();
		for (size_t k : s.baseOrder) out << ' ' << k;
		out << '\n';
		if (!out) throw std::runtime_error("writeProblem: writing " + path + " failed");
	}

	Problem readProblem(const std::string& path)
	{
		std::ifstream in(path);
		if (!in) throw std::runtime_error("readProblem: cannot open " + path);
		auto fail = [&](const std::string& what) { return std::runtime_error("readProblem: " + path + ": " + what); };
		std::string word, label;
		int         fileVersion = 0;
		Problem     problem;
		if (!(in >> word >> fileVersion >> label >> problem.step) || word != magic) throw fail("not a bcm-problem file");
		if (fileVersion < 1 || fileVersion > version)
			throw fail("version " + std::to_string(fileVersion) + ", this build reads 1 to " + std::to_string(version));
		Settings& s = problem.settings;
		int       measure = 0, order = 0;
		in >> word;
		readDouble(in, s.tolerance);
		in >> measure;
		readDouble(in, s.velocityFloor);
		in >> s.maxSweeps >> order;
		readDouble(in, s.relaxation);
		in >> s.seed >> s.andersonDepth >> s.checkEvery >> s.residualEvery;
		if (fileVersion >= 2 && (!readDouble(in, s.andersonRestart) || !(s.andersonRestart >= 1))) throw fail("bad andersonRestart on the settings line");
		if (!in || word != "settings" || measure < 0 || measure > int(Measure::VelocityOrResidual) || order < 0 || order > int(SweepOrder::Random))
			throw fail("bad settings line");
		s.measure = Measure(measure);
		s.order   = SweepOrder(order);
		size_t count = 0;
		if (!(in >> word >> count) || word != "bodies") throw fail("no bodies line");
		problem.bodies.resize(count);
		for (BodyDofs& b : problem.bodies) {
			int fixed = 0;
			getAll(in, b.v);
			getAll(in, b.w);
			getAll(in, b.invMass);
			getAll(in, b.invInertia);
			in >> fixed;
			b.fixed = fixed != 0;
		}
		if (!in || !(in >> word >> count) || word != "points") throw fail("bad bodies or no points line");
		problem.points.resize(count);
		for (Point& p : problem.points) {
			int law = 0;
			in >> p.a >> p.b >> law;
			getAll(in, p.ra);
			getAll(in, p.rb);
			getAll(in, p.frame);
			getAll(in, p.shift);
			getAll(in, p.r);
			getAll(in, p.uRef);
			readDouble(in, p.mu);
			readDouble(in, p.tensionCap);
			readDouble(in, p.shearCap);
			if (!in || law < 0 || law > int(Law::SignoriniCoulomb) || p.a < 0 || p.b < 0 || size_t(std::max(p.a, p.b)) >= problem.bodies.size())
				throw fail("bad point " + std::to_string(&p - problem.points.data()));
			p.law = Law(law);
			if (fileVersion >= 3) {
				getAll(in, p.W);
				if (!in) throw fail("bad Delassus block of point " + std::to_string(&p - problem.points.data()));
				prepareLocalSolve(p);
			} else
				computeDelassus(problem.bodies, p);
		}
		if (!(in >> word >> count) || word != "order") throw fail("no order line");
		s.baseOrder.resize(count);
		for (size_t& k : s.baseOrder)
			if (!(in >> k) || k >= problem.points.size()) throw fail("bad order line");
		return problem;
	}

} // namespace solver
} // namespace bcm
