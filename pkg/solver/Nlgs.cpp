#include "Nlgs.hpp"
#include "LawResidual.hpp"
#include "common/Processor.hpp"
#include "law/InterfaceLaw.hpp"
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <random>

namespace bcm {
namespace solver {

	namespace {
		// A point update in its three stages, so that two independent ones can be interleaved (updatePair).
		// 1. The point's local problem: u = W r + c with c = its velocity without its own impulse, plus the law's shift.
		[[gnu::always_inline]] inline Vec3 localShift(const std::vector<BodyDofs>& bodies, const Point& p) { return localVelocity(bodies, p) - p.W * p.r + p.shift; }
		// 2. Its law's exact solution.
		[[gnu::always_inline]] inline Vec3 localSolution(Point& p, const Vec3& c)
		{
			return p.law == Law::Cohesive ? law::solveCohesive(p.cohesive(), c, p.tensionCap, p.shearCap, &p.hints) : law::solveSignoriniCoulomb(p.W, p.Winv(), c, p.mu, p.r);
		}
		// 3. The (relaxed) correction applied to the bodies and the impulse; returns the point's term of the convergence
		// measure.  Measured: the correction the law asks for, not the relaxed one applied (ω < 1 would otherwise stop the
		// iteration when it is ω times closer to its tolerance than it is; ω = 1: the same bits).
		[[gnu::always_inline]] inline Vec3 relaxed(const Vec3& asked, const Settings& settings) { return settings.relaxation == 1 ? asked : Vec3(settings.relaxation * asked); }
		[[gnu::always_inline]] inline double measured(const Point& p, const Vec3& asked, const Settings& settings, double& size)
		{
			if (settings.measure == Measure::Impulse) {
				size = p.r.squaredNorm();
				return asked.squaredNorm();
			}
			size = 0;
			return (p.W * asked).squaredNorm();
		}

		// The local solve of one point and its impulse update; returns the point's term of the convergence measure.
		double updatePoint(std::vector<BodyDofs>& bodies, Point& p, const Settings& settings, double& size)
		{
			const Vec3 asked = localSolution(p, localShift(bodies, p)) - p.r;
			const Vec3 dr    = relaxed(asked, settings);
			applyImpulse(bodies, p, dr);
			p.r += dr;
			return measured(p, asked, settings, size);
		}

		// Two points that share no moving body, updated together: their updates commute (each reads and writes only its
		// own bodies), so this is updatePoint(p) then updatePoint(q) to the bit, with the two dependency chains of a point
		// update (bodies' velocities -> local solve -> impulse on the bodies) side by side for the processor to overlap.
		void updatePair(std::vector<BodyDofs>& bodies, Point& p, Point& q, const Settings& settings, double& termP, double& termQ, double& sizeP, double& sizeQ)
		{
			const Vec3 cp = localShift(bodies, p), cq = localShift(bodies, q);
			const Vec3 askedP = localSolution(p, cp) - p.r;
			const Vec3 askedQ = localSolution(q, cq) - q.r;
			const Vec3 drP = relaxed(askedP, settings), drQ = relaxed(askedQ, settings);
			applyImpulse(bodies, p, drP);
			applyImpulse(bodies, q, drQ);
			p.r += drP;
			q.r += drQ;
			termP = measured(p, askedP, settings, sizeP);
			termQ = measured(q, askedQ, settings, sizeQ);
		}

		// A forward sweep with the points of two consecutive runs (an interface's points, in the sweep's order) that share
		// no moving body updated in pairs: runs r0 r1 r2 and s0 s1 become (r0, s0) (r1, s1) r2, the same updates in an
		// order that only commutes independent ones, and the same bits (the measure's terms are kept per point and added
		// in the sweep's order, as sweepOnce adds them).  ~90 % of an impact's points are paired; 0.90 of the time per
		// update on the default impact's steps, replayed (docs/benchmarks.md).  Built on positions in the sweep's order,
		// which stay valid when the points are copied into that order (SweepLayout).
		struct PairedSweep {
			static constexpr uint32_t                  single = 0xffffffffu;
			std::vector<std::pair<uint32_t, uint32_t>> slots; // positions; second == single: a point on its own
			std::vector<double>                        terms, sizes; // per position
			int                                        pairedPoints = 0;
			PairedSweep(const std::vector<Point>& stored, const std::vector<size_t>& order, const std::vector<BodyDofs>& bodies)
			{
				const size_t n = order.size();
				terms.resize(n);
				sizes.resize(n);
				auto point  = [&](size_t k) -> const Point& { return stored[order[k]]; };
				auto runEnd = [&](size_t i) {
					size_t j = i + 1;
					while (j < n && point(j).a == point(i).a && point(j).b == point(i).b) ++j;
					return j;
				};
				auto shares = [&](const Point& x, const Point& y) {
					for (int body : { x.a, x.b })
						if (!bodies[size_t(body)].fixed && (body == y.a || body == y.b)) return true;
					return false;
				};
				for (size_t i = 0; i < n;) {
					const size_t e = runEnd(i);
					if (e < n && !shares(point(i), point(e))) {
						const size_t f = runEnd(e);
						size_t       x = i, y = e;
						for (; x < e && y < f; ++x, ++y) {
							slots.emplace_back(uint32_t(x), uint32_t(y));
							pairedPoints += 2;
						}
						for (; x < e; ++x) slots.emplace_back(uint32_t(x), single);
						for (; y < f; ++y) slots.emplace_back(uint32_t(y), single);
						i = f;
					} else {
						for (size_t x = i; x < e; ++x) slots.emplace_back(uint32_t(x), single);
						i = e;
					}
				}
			}
			// Points beyond the last-level cache (Settings::prefetchAbove) are requested `ahead` slots before they are
			// updated, each of their cache lines: the hardware's stream prefetch does not keep up with two streams of
			// points of 500-odd bytes (0.80–0.85 of the time per update at 1,000 cells; within the cache the requests only
			// cost instructions, 1.04–1.05 of the time at 100 and 300 cells: docs/benchmarks.md).  A point need not start a
			// cache line: its last byte's line is requested too.
			static constexpr size_t ahead = 4;
			static void request(const Point& p)
			{
				const char* bytes = reinterpret_cast<const char*>(&p);
				for (size_t line = 0; line < sizeof(Point); line += 64) __builtin_prefetch(bytes + line);
				__builtin_prefetch(bytes + sizeof(Point) - 1);
			}
			template <bool Prefetch> void updateAll(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const std::vector<size_t>& order, const Settings& settings)
			{
				for (size_t s = 0; s < slots.size(); ++s) {
					if (Prefetch && s + ahead < slots.size()) {
						const auto [x, y] = slots[s + ahead];
						request(points[order[x]]);
						if (y != single) request(points[order[y]]);
					}
					const auto [i, j] = slots[s];
					if (j == single) terms[i] = updatePoint(bodies, points[order[i]], settings, sizes[i]);
					else updatePair(bodies, points[order[i]], points[order[j]], settings, terms[i], terms[j], sizes[i], sizes[j]);
				}
			}
			std::pair<double, double> sweep(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const std::vector<size_t>& order, const Settings& settings, long& updates)
			{
				if (settings.prefetchAbove >= 0 && points.size() > size_t(settings.prefetchAbove)) updateAll<true>(bodies, points, order, settings);
				else updateAll<false>(bodies, points, order, settings);
				double change = 0, size = 0;
				for (size_t k = 0; k < terms.size(); ++k) {
					change += terms[k];
					size += sizes[k];
				}
				updates += long(terms.size());
				return { change, size };
			}
		};

		// The forward order split by domain (slabs stacked in order): part d holds the points (in `order`'s order) whose
		// moving bodies lie in domains d and d + 1 or in d alone, so that the parts of even domains share no moving body,
		// nor those of odd ones; the last part holds the rest (bodies of no domain, or of domains further apart).
		std::vector<std::vector<size_t>> splitByDomain(const std::vector<Point>& points, const std::vector<size_t>& order, const Settings& settings)
		{
			std::vector<std::vector<size_t>> parts(size_t(settings.domains) + 1);
			auto domainOf = [&](int body) { return size_t(body) < settings.bodyDomain.size() ? settings.bodyDomain[size_t(body)] : -1; };
			for (size_t k : order) {
				int a = domainOf(points[k].a), b = domainOf(points[k].b);
				if (a < 0) a = b;
				if (b < 0) b = a;
				const int low = std::min(a, b);
				parts[low >= 0 && std::max(a, b) - low <= 1 && low < settings.domains ? size_t(low) : parts.size() - 1].push_back(k);
			}
			return parts;
		}

		// work(d) for every part d: the even domains' parts side by side on up to settings.threads threads, then the odd
		// ones', then the last part.  The same updates as part 0, 2, 4, ..., 1, 3, ..., last in sequence, on any number of
		// threads: parts side by side share no moving body.
		template <class Work> void forEachPart(const std::vector<std::vector<size_t>>& parts, const Settings& settings, Work work)
		{
			const long domains = long(parts.size()) - 1;
			const long widest  = (domains + 1) / 2; // parts side by side in a phase
			// one parallel region for both phases (a sweep of 100 cells lasts ~0.2 ms: each region's start counts)
#pragma omp parallel num_threads(std::max(1, std::min(settings.threads, int(widest)))) if (settings.threads > 1 && widest > 1)
			for (long parity = 0; parity < 2; ++parity) {
				const long count = (domains - parity + 1) / 2;
#pragma omp for schedule(static, 1)
				for (long k = 0; k < count; ++k) work(size_t(parity + 2 * k));
			}
			work(parts.size() - 1);
		}

		// One sweep over the parts, each in pairs where it can (PairedSweep over the part's points).  Each part's sums
		// of the measure are added in part order, so that they do not depend on the threads.
		std::pair<double, double> domainSweep(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const std::vector<std::vector<size_t>>& parts,
		                                      std::vector<PairedSweep>& paired, const Settings& settings)
		{
			std::vector<std::pair<double, double>> sums(parts.size(), { 0., 0. });
			forEachPart(parts, settings, [&](size_t d) {
				if (!paired.empty()) {
					long updates = 0;
					sums[d]      = paired[d].sweep(bodies, points, parts[d], settings, updates);
					return;
				}
				double change = 0, size = 0; // locals: sums[] side by side would share a cache line between threads
				for (size_t k : parts[d]) {
					double s = 0;
					change += updatePoint(bodies, points[k], settings, s);
					size += s;
				}
				sums[d] = { change, size };
			});
			double change = 0, size = 0;
			for (const auto& [c, s] : sums) {
				change += c;
				size += s;
			}
			return { change, size };
		}

		// V = V_free + M⁻¹ H r part by part (bodies hold V_free), so that each body adds its impulses in an
		// order that does not depend on the threads.
		void applyByParts(std::vector<BodyDofs>& bodies, const std::vector<Point>& points, const std::vector<std::vector<size_t>>& parts, const Settings& settings)
		{
			forEachPart(parts, settings, [&](size_t d) {
				for (size_t k : parts[d]) applyImpulse(bodies, points[k], points[k].r);
			});
		}

		// What the compression passes revisit: contacts, and intact points whose normal impulse is not held at its
		// tension cap (there it is a given pull, whatever the velocities).
		bool carriesCompression(const Point& p) { return p.law == Law::SignoriniCoulomb || p.r[0] > -p.tensionCap; }

		// One Gauss–Seidel sweep, then settings.compressionPasses passes over the points it left carrying compression
		// (collected in `held`, kept by the caller so that no sweep allocates); returns the measure over all of them
		// (numerator, denominator) and adds the updates made to `updates`.
		std::pair<double, double> sweepOnce(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const std::vector<size_t>& order, bool backward, const Settings& settings, std::vector<size_t>& held, long& updates)
		{
			double     change = 0, size = 0;
			const bool passes = settings.compressionPasses > 0;
			held.clear();
			for (size_t k = 0; k < order.size(); ++k) {
				const size_t index = order[backward ? order.size() - 1 - k : k];
				double       s     = 0;
				change += updatePoint(bodies, points[index], settings, s);
				size += s;
				if (passes && carriesCompression(points[index])) held.push_back(index);
			}
			for (int pass = 0; pass < settings.compressionPasses; ++pass)
				for (size_t index : held) {
					double s = 0;
					change += updatePoint(bodies, points[index], settings, s);
					size += s;
				}
			updates += long(order.size() + size_t(std::max(0, settings.compressionPasses)) * held.size());
			return { change, size };
		}

		// work(k) for k in [0, n) on up to `threads` threads, in static blocks, where n reaches `least` (below it a
		// parallel region costs more than it saves: the vectors of 1,500 points take microseconds)
		template <class Work> void forEach(size_t n, int threads, Work work, size_t least = 4096)
		{
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(static) if (threads > 1 && n >= least)
			for (long k = 0; k < long(n); ++k) work(size_t(k));
		}

		// Four partial sums per dot product: YADE builds Eigen unvectorised, and its dot is then one serial chain of
		// additions, latency-bound.  Lanes accumulate x[k]·y[k] at k mod 4, the last n mod 4 terms go to lane 0.
		struct DotLanes {
			double s[4] = { 0, 0, 0, 0 };
			double sum() const { return (s[0] + s[1]) + (s[2] + s[3]); }
			// adds the terms [begin, end): begin a multiple of 4, and end one as well unless it is the vectors' end
			// (the lanes in locals: in s[] the compiler must assume x and y may alias them, and keeps them in memory)
			void add(const double* x, const double* y, Eigen::Index begin, Eigen::Index end)
			{
				double       s0 = s[0], s1 = s[1], s2 = s[2], s3 = s[3];
				Eigen::Index k  = begin;
				for (; k + 4 <= end; k += 4) {
					s0 += x[k] * y[k];
					s1 += x[k + 1] * y[k + 1];
					s2 += x[k + 2] * y[k + 2];
					s3 += x[k + 3] * y[k + 3];
				}
				for (; k < end; ++k) s0 += x[k] * y[k];
				s[0] = s0;
				s[1] = s1;
				s[2] = s2;
				s[3] = s3;
			}
		};

		// f = g - x, ΔF = f - f⁻, ΔG = g - g⁻, and f, g kept as the last ones (restrict: so that it vectorises)
		[[gnu::always_inline]] inline void newColumns(const double* __restrict g, const double* __restrict x, double* __restrict lastF, double* __restrict lastG,
		                                              double* __restrict dF, double* __restrict dG, Eigen::Index n)
		{
			for (Eigen::Index k = 0; k < n; ++k) {
				const double f = g[k] - x[k];
				dF[k]          = f - lastF[k];
				lastF[k]       = f;
				dG[k]          = g[k] - lastG[k];
				lastG[k]       = g[k];
			}
		}
		// Anderson's two passes over a block [begin, end) of its vectors, the bulk of its per-sweep work.
		// The first: newColumns, then the lanes of ΔF_new·ΔF_j (the Gram matrix's new row) and of ΔF_j·f (the right-hand
		// side) for the m columns (ΔF_new among them: not restrict here).
		[[gnu::always_inline]] inline void newColumnsAndDots(const double* g, const double* x, double* lastF, double* lastG, double* dFnew, double* dGnew,
		                                                     const double* const* columnsF, size_t m, DotLanes* row, DotLanes* rhs, Eigen::Index begin,
		                                                     Eigen::Index end)
		{
			newColumns(g + begin, x + begin, lastF + begin, lastG + begin, dFnew + begin, dGnew + begin, end - begin);
			for (size_t j = 0; j < m; ++j) {
				row[j].add(dFnew, columnsF[j], begin, end);
				rhs[j].add(columnsF[j], lastF, begin, end);
			}
		}
		// The other: out = g - Σ γ_j ΔG_j, the terms subtracted in j's order.
		[[gnu::always_inline]] inline void combineColumns(double* __restrict out, const double* __restrict g, const double* const* columnsG, const double* gamma,
		                                                  size_t m, Eigen::Index begin, Eigen::Index end)
		{
			for (Eigen::Index k = begin; k < end; ++k) out[k] = g[k];
			for (size_t j = 0; j < m; ++j) {
				const double              cj = gamma[j];
				const double* __restrict d  = columnsG[j];
				for (Eigen::Index k = begin; k < end; ++k) out[k] -= cj * d[k];
			}
		}
		// The two passes built twice on x86-64 with GCC: for AVX2 (twice the width of the baseline's SSE2 code) and the
		// baseline (Settings::vectorKernels picks).  Neither uses fused multiply-adds, so both round every lane of every sum
		// the same way in the same order: the same bits (C++ test), whichever the machine has.
		struct AndersonKernels {
			void (*columnsAndDots)(const double*, const double*, double*, double*, double*, double*, const double* const*, size_t, DotLanes*, DotLanes*,
			                       Eigen::Index, Eigen::Index);
			void (*combine)(double*, const double*, const double* const*, const double*, size_t, Eigen::Index, Eigen::Index);
		};
		void columnsAndDotsBaseline(const double* g, const double* x, double* lastF, double* lastG, double* dFnew, double* dGnew, const double* const* columnsF,
		                            size_t m, DotLanes* row, DotLanes* rhs, Eigen::Index begin, Eigen::Index end)
		{
			newColumnsAndDots(g, x, lastF, lastG, dFnew, dGnew, columnsF, m, row, rhs, begin, end);
		}
		void combineBaseline(double* out, const double* g, const double* const* columnsG, const double* gamma, size_t m, Eigen::Index begin, Eigen::Index end)
		{
			combineColumns(out, g, columnsG, gamma, m, begin, end);
		}
#ifdef BCM_AVX2_BUILDS
		__attribute__((target("avx2"))) void columnsAndDotsAvx2(const double* g, const double* x, double* lastF, double* lastG, double* dFnew, double* dGnew,
		                                                        const double* const* columnsF, size_t m, DotLanes* row, DotLanes* rhs, Eigen::Index begin,
		                                                        Eigen::Index end)
		{
			newColumnsAndDots(g, x, lastF, lastG, dFnew, dGnew, columnsF, m, row, rhs, begin, end);
		}
		__attribute__((target("avx2"))) void combineAvx2(double* out, const double* g, const double* const* columnsG, const double* gamma, size_t m,
		                                                 Eigen::Index begin, Eigen::Index end)
		{
			combineColumns(out, g, columnsG, gamma, m, begin, end);
		}
#endif
		AndersonKernels andersonKernels(VectorKernels choice)
		{
#ifdef BCM_AVX2_BUILDS
			if (choice == VectorKernels::Best && processorHasAvx2()) return { columnsAndDotsAvx2, combineAvx2 };
#endif
			(void)choice;
			return { columnsAndDotsBaseline, combineBaseline };
		}

		// Anderson acceleration (type II) of the fixed point r = G(r), G one sweep: the next iterate combines
		// the last `depth` sweep results so as to minimise the combined residual G(r) - r.  The least-squares
		// problem min |f - ΔF γ| is solved through its m×m normal equations, whose Gram matrix is updated
		// by one column per sweep (m dot products), instead of a QR of the 3N×m matrix every sweep.
		// The 3N-vectors (N up to tens of thousands of points: megabytes each) are swept in blocks that stay in the
		// first-level cache, every quantity of a block computed while it is there: two passes over memory per sweep
		// instead of ~4m + 10 (the dot products' lanes run on across blocks, so the sums are the unblocked ones, to the bit).
		class Anderson {
		public:
			// chunked: the dot products summed chunk by chunk (fixed chunks of `chunk` doubles, each with its own lanes,
			// the chunks' sums added in order) and the passes over the chunks shared by `threads` threads: the same bits
			// on any number of threads (not the unchunked sums' bits).  For sweeps in domains, whose threads would
			// otherwise wait on this serial vector work (a third of a 2-domain sweep's time on two threads).
			Anderson(size_t depth, bool chunked, int threads, VectorKernels kernels)
			    : depth(depth), chunked(chunked), threads(std::max(1, threads)), kernels(andersonKernels(kernels)), gram(Eigen::MatrixXd::Zero(depth, depth)) {}
			// Given x (impulses before the sweep) and g = G(x), returns the accelerated next iterate in `out`, and
			// in `velocitiesOut` the bodies' velocities for it from theirs after the sweep (`velocities`): they are
			// affine in the impulses, so the same combination gives them without re-applying every impulse.
			void next(const Eigen::VectorXd& x, const Eigen::VectorXd& g, Eigen::VectorXd& out, const Eigen::VectorXd& velocities, Eigen::VectorXd& velocitiesOut)
			{
				const Eigen::Index n = g.size();
				out.resize(n);
				velocitiesOut = velocities;
				if (!hasLast) { // f = g - x and g become the last ones; the iterate is the sweep's
					lastF   = g - x;
					lastG   = g;
					lastV   = velocities;
					hasLast = true;
					out     = g;
					return;
				}
				const size_t slot = count < depth ? count : oldest;
				if (dF.size() < depth) {
					dF.emplace_back(n);
					dG.emplace_back(n);
					dV.emplace_back(velocities.size());
				}
				if (count < depth) ++count;
				else oldest = (oldest + 1) % depth;
				const size_t m = count;
				dV[slot]       = velocities - lastV;
				lastV          = velocities;
				// one pass: f = g - x (kept as the next lastF), the new columns ΔF = f - f⁻, ΔG = g - g⁻, and the
				// partial sums of ΔF_slot·ΔF_j (the Gram matrix's new row) and ΔF_j·f (the right-hand side)
				double* fs  = lastF.data();
				double* gs  = lastG.data();
				double* dFs = dF[slot].data();
				double* dGs = dG[slot].data();
				const double* gk = g.data();
				const double* xk = x.data();
				// lanes of chunk c for column j: row[c m + j], rhsLanes[c m + j]; unchunked, one chunk of n
				const Eigen::Index span   = chunked ? chunk : std::max<Eigen::Index>(n, 1);
				const size_t       chunks = size_t((n + span - 1) / span);
				std::vector<DotLanes> row(chunks * m), rhsLanes(chunks * m);
				std::vector<const double*> columnsF(m), columnsG(m);
				for (size_t j = 0; j < m; ++j) columnsF[j] = dF[j].data(), columnsG[j] = dG[j].data();
				auto firstPass = [&](size_t c) {
					for (Eigen::Index begin = Eigen::Index(c) * span; begin < std::min(n, Eigen::Index(c + 1) * span); begin += block) {
						const Eigen::Index end = std::min(n, begin + block);
						kernels.columnsAndDots(gk, xk, fs, gs, dFs, dGs, columnsF.data(), m, &row[c * m], &rhsLanes[c * m], begin, end);
					}
				};
				forEach(chunks, threads, firstPass, 4);
				Eigen::VectorXd rhs(m);
				for (size_t j = 0; j < m; ++j) {
					double rowSum = 0, rhsSum = 0;
					for (size_t c = 0; c < chunks; ++c) {
						rowSum += row[c * m + j].sum();
						rhsSum += rhsLanes[c * m + j].sum();
					}
					gram(slot, j) = gram(j, slot) = rowSum;
					rhs[Eigen::Index(j)]          = rhsSum;
				}
				Eigen::MatrixXd G = gram.topLeftCorner(Eigen::Index(m), Eigen::Index(m));
				G.diagonal().array() += 1e-14 * G.diagonal().maxCoeff() + 1e-300; // round-off level: keeps it definite
				const Eigen::VectorXd gamma = G.ldlt().solve(rhs);
				if (!gamma.allFinite()) {
					out = g;
					return;
				}
				// the other pass: out = g - Σ γ_j ΔG_j, the terms subtracted in j's order
				double* o = out.data();
				forEach(chunks, threads, [&](size_t c) {
					for (Eigen::Index begin = Eigen::Index(c) * span; begin < std::min(n, Eigen::Index(c + 1) * span); begin += block)
						kernels.combine(o, gk, columnsG.data(), gamma.data(), m, begin, std::min(n, begin + block));
				}, 4);
				for (size_t j = 0; j < m; ++j) velocitiesOut -= gamma[Eigen::Index(j)] * dV[j];
			}
			void restart()
			{
				count = oldest = 0;
				hasLast        = false;
			}

		private:
			static constexpr Eigen::Index block = 256; // doubles: 2 KB of each of the m + 6 vectors a pass reads, within a 32 KB L1
			static constexpr Eigen::Index chunk = 8 * block;
			size_t                       depth;
			bool                         chunked;
			int                          threads;
			AndersonKernels              kernels;
			size_t                       count = 0, oldest = 0;
			Eigen::MatrixXd              gram;
			std::vector<Eigen::VectorXd> dF, dG, dV;
			Eigen::VectorXd              lastF, lastG, lastV;
			bool                         hasLast = false;
		};

		void gatherVelocities(const std::vector<BodyDofs>& bodies, Eigen::VectorXd& v)
		{
			v.resize(6 * bodies.size());
			for (size_t k = 0; k < bodies.size(); ++k) v.segment<6>(6 * k) << bodies[k].v, bodies[k].w;
		}
		void scatterVelocities(const Eigen::VectorXd& v, std::vector<BodyDofs>& bodies)
		{
			for (size_t k = 0; k < bodies.size(); ++k)
				if (!bodies[k].fixed) {
					bodies[k].v = v.segment<3>(6 * k);
					bodies[k].w = v.segment<3>(6 * k + 3);
				}
		}

		// The points as the sweeps read them: the caller's array, or (SweepLayout::into) a copy in the forward sweep's
		// order, so that a sweep streams through memory instead of jumping (0.88 of the time per update at 1,000 cells,
		// 0.97 on the default impact's hard steps, replayed).  Whatever is summed over all points (Anderson's vectors,
		// the laws' residual) is taken in the caller's order through `slot`: the same iteration to the last bit.
		struct SweepLayout {
			std::vector<Point>* active;
			std::vector<Point>  sorted;
			std::vector<size_t> slot;     // slot[i]: where the caller's point i is in *active (empty: the caller's array)
			std::vector<size_t> callerOf; // callerOf[k]: the caller's index of the point at place k of *active
			std::optional<LawResidual> laws; // the laws' residual test, in the caller's order: made at the solve's first test
			explicit SweepLayout(std::vector<Point>& points) : active(&points) {}
			void         into(std::vector<Point>& points, std::vector<size_t>& order)
			{
				sorted.resize(points.size());
				slot.resize(points.size());
				callerOf.resize(points.size());
				for (size_t k = 0; k < order.size(); ++k) {
					sorted[k]      = points[order[k]];
					slot[order[k]] = k;
					callerOf[k]    = order[k];
				}
				std::iota(order.begin(), order.end(), 0);
				active = &sorted;
			}
			void back(std::vector<Point>& points)
			{
				if (!slot.empty())
					for (size_t i = 0; i < points.size(); ++i) points[i] = sorted[slot[i]];
			}
			// the caller's index of place k of *active
			size_t caller(size_t k) const { return callerOf.empty() ? k : callerOf[k]; }
		};

		// The passes below over all points visit them where they lie (*active's order: in sequence once the points are
		// copied into the sweep's order, where the caller's order would jump through megabytes at 1,000 cells) and keep
		// each point's numbers at its caller's index: the same vectors and sums, to the bit.
		void gather(SweepLayout& points, size_t n, Eigen::VectorXd& x, int threads)
		{
			x.resize(Eigen::Index(3 * n));
			const std::vector<Point>& at = *points.active;
			forEach(n, threads, [&](size_t k) { x.segment<3>(Eigen::Index(3 * points.caller(k))) = at[k].r; });
		}
		void scatter(const Eigen::VectorXd& x, SweepLayout& points, size_t n, int threads)
		{
			std::vector<Point>& at = *points.active;
			forEach(n, threads, [&](size_t k) { at[k].r = x.segment<3>(Eigen::Index(3 * points.caller(k))); });
		}

		// squaredLawResidual(bodies, points, 1), its terms added in the caller's order; chunked (domains), in fixed chunks
		// of points whose sums are added in order, shared by `threads` threads: the same bits on any number of them.
		// The impulses are read from `impulses` (3 per point, caller's order: the sweep's result as gathered for Anderson)
		// if given, else gathered from the points.
		double lawResidual(const std::vector<BodyDofs>& bodies, SweepLayout& points, size_t n, bool chunked, int threads, const Eigen::VectorXd* impulses,
		                   VectorKernels kernels)
		{
			const std::vector<Point>& at = *points.active;
			if (!points.laws)
				points.laws.emplace(n, [&](size_t i) -> const Point& { return at[points.slot.empty() ? i : points.slot[i]]; }, kernels == VectorKernels::Best);
			Eigen::VectorXd gathered;
			if (!impulses) {
				gather(points, n, gathered, threads);
				impulses = &gathered;
			}
			const size_t        span   = chunked ? 512 : std::max<size_t>(n, 1);
			const size_t        chunks = (n + span - 1) / span;
			std::vector<double> sums(chunks, 0.);
			forEach(chunks, chunked ? threads : 1, [&](size_t c) { sums[c] = points.laws->sum(bodies, impulses->data(), c * span, std::min(n, (c + 1) * span)); }, 8);
			double sum = 0;
			for (double x : sums) sum += x;
			return sum;
		}
	}

	std::vector<double> slabWeights(const std::vector<Point>& points, const std::vector<BodyDofs>& bodies)
	{
		std::vector<double> weight(bodies.size(), 0);
		for (const Point& p : points) {
			weight[size_t(p.a)] += 0.5;
			weight[size_t(p.b)] += 0.5;
		}
		for (size_t i = 0; i < bodies.size(); ++i)
			if (bodies[i].fixed) weight[i] = 0;
		return weight;
	}

	std::vector<int> slabsByHeight(const std::vector<double>& height, const std::vector<double>& weight, int domains)
	{
		std::vector<std::pair<double, int>> stacked;
		double                              total = 0;
		for (size_t i = 0; i < weight.size(); ++i)
			if (weight[i] > 0) {
				stacked.push_back({ height[i], int(i) });
				total += weight[i];
			}
		std::sort(stacked.begin(), stacked.end());
		std::vector<int> slab(weight.size(), -1);
		double           below = 0;
		for (const auto& [h, i] : stacked) {
			slab[size_t(i)] = std::min(domains - 1, int(domains * (below + 0.5 * weight[size_t(i)]) / total));
			below += weight[size_t(i)];
		}
		return slab;
	}

	Report solve(std::vector<BodyDofs>& bodies, std::vector<Point>& points, const Settings& settings)
	{
		Report rep;
		const std::vector<BodyDofs> free = bodies; // velocities without impulses, to re-apply accelerated ones
		applyAllImpulses(bodies, free, points);
		if (points.empty()) return rep;
		// a cohesive point whose warm start sits at its tension cap is first solved that way (one disk minimisation instead
		// of two, the same optimum: solveCohesive checks it): most intact points of an impact do, step after step
		for (Point& p : points)
			if (p.law == Law::Cohesive && law::atTensionCap(p.r, p.tensionCap)) p.hints.tensionBound = true;
		std::vector<size_t> order(points.size());
		std::iota(order.begin(), order.end(), 0);
		if (settings.baseOrder.size() == points.size()) order = settings.baseOrder;
		std::mt19937 rng(settings.seed);
		rep.converged   = false;
		const double velocity = referenceSquared(points, settings.velocityFloor);
		Eigen::VectorXd x, g, nxt, velocities, nextVelocities;
		bool            scattered = false; // the points' impulses are nxt's
		double          lastResidual = 1e300;
		const bool      split        = settings.order == SweepOrder::Forward && settings.domains > 1 && !settings.bodyDomain.empty();
		const auto      parts        = split ? splitByDomain(points, order, settings) : std::vector<std::vector<size_t>>();
		auto            sweptParts   = parts; // where the sweeps find each part's points: in `points`, then in the layout
		rep.joiningPoints            = split ? int(parts.back().size()) : 0;
		// in domains the vector work between sweeps is shared by the sweeps' threads, in chunks that do not depend on them
		const int vectorThreads = split ? std::max(1, settings.threads) : 1;
		Anderson  anderson(size_t(std::max(0, settings.andersonDepth)), split, vectorThreads, settings.vectorKernels);
		std::vector<size_t> held;
		held.reserve(points.size());
		SweepLayout layout(points);
		const size_t n = points.size();
		// forward sweeps without compression passes (whose revisits follow the points carrying compression) go in pairs
		std::optional<PairedSweep> paired;
		std::vector<PairedSweep>   pairedParts;
		if (settings.order == SweepOrder::Forward && settings.compressionPasses <= 0 && settings.pairedUpdates) {
			if (!split) {
				paired.emplace(points, order, bodies);
				rep.pairedPoints = paired->pairedPoints;
			} else
				for (const auto& part : parts) {
					pairedParts.emplace_back(points, part, bodies);
					rep.pairedPoints += pairedParts.back().pairedPoints;
				}
		}
		for (int sweep = 0; sweep < settings.maxSweeps; ++sweep) {
			// a step that is still unsolved after a few sweeps (most quiet steps take fewer) pays the copy once
			if (sweep == settings.sweepLayoutAfter && settings.order == SweepOrder::Forward && !split && settings.baseOrder.size() == n)
				layout.into(points, order);
			if (sweep == settings.sweepLayoutAfter && split) { // each part's points side by side, in the part's order
				std::vector<size_t> byPart;
				byPart.reserve(n);
				for (auto& part : sweptParts) {
					const size_t first = byPart.size();
					byPart.insert(byPart.end(), part.begin(), part.end());
					std::iota(part.begin(), part.end(), first);
				}
				layout.into(points, byPart);
			}
			if (settings.order == SweepOrder::Random) std::shuffle(order.begin(), order.end(), rng);
			const bool backward = settings.order == SweepOrder::Alternating && (sweep % 2 == 1);
			// the impulses before the sweep: after an Anderson step they are the combination just scattered, to the bit
			if (settings.andersonDepth > 0) {
				if (scattered) x.swap(nxt);
				else gather(layout, n, x, vectorThreads);
				scattered = false;
			}
			if (split) rep.updates += long(points.size());
			auto [change, size] = split    ? domainSweep(bodies, *layout.active, sweptParts, pairedParts, settings)
			                      : paired ? paired->sweep(bodies, *layout.active, order, settings, rep.updates)
			                               : sweepOnce(bodies, *layout.active, order, backward, settings, held, rep.updates);
			if (settings.measure != Measure::Impulse) size = velocity;
			if (settings.measure == Measure::Residual) change = lawResidual(bodies, layout, n, split, vectorThreads, nullptr, settings.vectorKernels);
			rep.sweeps   = sweep + 1;
			rep.residual = size > 0 ? std::sqrt(change / size) : std::sqrt(change);
			if (settings.recordHistory) {
				rep.history.push_back(rep.residual);
				rep.lawHistory.push_back(-1);
			}
			const bool checked = (sweep + 1) % std::max(1, settings.checkEvery) == 0 || sweep + 1 == settings.maxSweeps;
			if (checked && rep.residual <= settings.tolerance) {
				rep.converged = true;
				break;
			}
			// Anderson's step below reads the sweep's impulses: gathered first, the laws' residual reads them there
			const bool accelerate = settings.andersonDepth > 0 && sweep + 1 < settings.maxSweeps;
			if (accelerate) gather(layout, n, g, vectorThreads);
			if (settings.measure == Measure::VelocityOrResidual && sweep % std::max(1, settings.residualEvery) == 0) {
				const double sum  = lawResidual(bodies, layout, n, split, vectorThreads, accelerate ? &g : nullptr, settings.vectorKernels);
				const double laws = velocity > 0 ? std::sqrt(sum / velocity) : std::sqrt(sum);
				if (settings.recordHistory) rep.lawHistory.back() = laws;
				if (laws <= settings.tolerance) {
					rep.residual  = laws;
					rep.converged = true;
					break;
				}
			}
			if (accelerate) { // the last iterate stays a sweep's (feasible)
				// a clearly increasing residual means the combination misleads: start the memory afresh
				if (rep.residual > settings.andersonRestart * lastResidual) {
					anderson.restart();
					++rep.andersonRestarts;
				}
				lastResidual              = rep.residual;
				gatherVelocities(bodies, velocities);
				anderson.next(x, g, nxt, velocities, nextVelocities);
				scatter(nxt, layout, n, vectorThreads);
				scatterVelocities(nextVelocities, bodies);
				scattered = true;
			}
		}
		if (settings.relaxation != 1) {
			// A relaxed iterate is a step short of every point's own solution: its impulse only tends to a binding cap,
			// and the law reads "at its cap" (opening, slip, failure work) from the impulse itself.  One plain sweep
			// ends the step on the laws' own solutions.
			Settings plain   = settings;
			plain.relaxation = 1;
			plain.compressionPasses = 0;
			if (split) {
				domainSweep(bodies, *layout.active, sweptParts, pairedParts, plain);
				rep.updates += long(points.size());
			} else sweepOnce(bodies, *layout.active, order, false, plain, held, rep.updates);
			++rep.sweeps;
		}
		layout.back(points);
		if (settings.andersonDepth > 0) {
			// the combined velocities carry the round-off of every sweep: V = V_free + M⁻¹ H r exactly again, as the
			// energy identity needs (by parts in domains: each body adds its impulses in a thread-independent order)
			if (split) {
				bodies = free;
				applyByParts(bodies, points, parts, settings);
			} else applyAllImpulses(bodies, free, points);
		}
		return rep;
	}

} // namespace solver
} // namespace bcm
