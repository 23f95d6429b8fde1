#include "LawResidual.hpp"
#include "common/Processor.hpp"
#include <algorithm>
#ifdef BCM_AVX2_BUILDS
#include <immintrin.h>
#endif

namespace bcm {
namespace solver {

	void LawResidual::set(size_t i, const Point& p)
	{
		Block&       b = blocks[i / 4];
		const size_t k = i % 4;
		for (int row = 0; row < 3; ++row)
			for (int col = 0; col < 3; ++col) b.frame[3 * col + row][k] = p.frame(row, col);
		for (int c = 0; c < 3; ++c) {
			b.ra[c][k]    = p.ra[c];
			b.rb[c][k]    = p.rb[c];
			b.shift[c][k] = p.shift[c];
		}
		const bool cohesive = p.law == Law::Cohesive;
		b.rho[k]      = 1. / p.W(0, 0); // squaredLawResidual(bodies, p, 1)'s ρ
		b.tension[k]  = cohesive ? p.tensionCap : 0.;
		b.shearCap[k] = p.shearCap;
		b.mu[k]       = p.mu;
		b.cohesive[k] = cohesive ? 1. : 0.;
		b.a[k]        = p.a;
		b.b[k]        = p.b;
	}

	namespace {
		// lane k of a block, through the scalar function
		double laneTerm(const LawResidual::Block& b, size_t k, const std::vector<BodyDofs>& bodies, const double* r)
		{
			Mat3 frame;
			for (int row = 0; row < 3; ++row)
				for (int col = 0; col < 3; ++col) frame(row, col) = b.frame[3 * col + row][k];
			const Vec3   ra(b.ra[0][k], b.ra[1][k], b.ra[2][k]), rb(b.rb[0][k], b.rb[1][k], b.rb[2][k]), shift(b.shift[0][k], b.shift[1][k], b.shift[2][k]);
			const Vec3   impulse(r[0], r[1], r[2]);
			const double shear = b.cohesive[k] != 0 ? b.shearCap[k] : b.mu[k] * (impulse[0] > 0 ? impulse[0] : 0.);
			return squaredLawResidual(bodies[size_t(b.a[k])], bodies[size_t(b.b[k])], ra, rb, frame, shift, impulse, b.rho[k], b.tension[k], shear);
		}

#ifdef BCM_AVX2_BUILDS
		__attribute__((target("avx2"), always_inline)) inline __m256d lanes(double x0, double x1, double x2, double x3) { return _mm256_set_pd(x3, x2, x1, x0); }
		// The terms of blocks [first, last) four lanes at a time, each lane the scalar function's operations in its order,
		// into out[0, 4 (last - first)).
		__attribute__((target("avx2"))) void blockTermsAvx2(const LawResidual::Block* blocks, size_t first, size_t last, const std::vector<BodyDofs>& bodies,
		                                                    const double* impulses, double* out)
		{
			const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.), tiny = _mm256_set1_pd(1e-300), sign = _mm256_set1_pd(-0.);
			for (size_t q = first; q < last; ++q) {
				const LawResidual::Block& b = blocks[q];
				const double*             r = impulses + 12 * q;
				const BodyDofs *          A[4], *B[4];
				for (int k = 0; k < 4; ++k) {
					A[k] = &bodies[size_t(b.a[k])];
					B[k] = &bodies[size_t(b.b[k])];
				}
				__m256d av[3], aw[3], bv[3], bw[3], ra[3], rb[3], rr[3];
				for (int c = 0; c < 3; ++c) {
					av[c] = lanes(A[0]->v[c], A[1]->v[c], A[2]->v[c], A[3]->v[c]);
					aw[c] = lanes(A[0]->w[c], A[1]->w[c], A[2]->w[c], A[3]->w[c]);
					bv[c] = lanes(B[0]->v[c], B[1]->v[c], B[2]->v[c], B[3]->v[c]);
					bw[c] = lanes(B[0]->w[c], B[1]->w[c], B[2]->w[c], B[3]->w[c]);
					ra[c] = _mm256_load_pd(b.ra[c]);
					rb[c] = _mm256_load_pd(b.rb[c]);
					rr[c] = lanes(r[c], r[3 + c], r[6 + c], r[9 + c]);
				}
				// (v + w × arm) of each body, component c: v_c + (w_{c+1} arm_{c+2} - w_{c+2} arm_{c+1})
				__m256d relative[3];
				for (int c = 0; c < 3; ++c) {
					const int     c1 = (c + 1) % 3, c2 = (c + 2) % 3;
					const __m256d atB = _mm256_add_pd(bv[c], _mm256_sub_pd(_mm256_mul_pd(bw[c1], rb[c2]), _mm256_mul_pd(bw[c2], rb[c1])));
					const __m256d atA = _mm256_add_pd(av[c], _mm256_sub_pd(_mm256_mul_pd(aw[c1], ra[c2]), _mm256_mul_pd(aw[c2], ra[c1])));
					relative[c]       = _mm256_sub_pd(atB, atA);
				}
				const __m256d rho = _mm256_load_pd(b.rho);
				__m256d       z[3];
				for (int i = 0; i < 3; ++i) {
					const __m256d sum01 = _mm256_add_pd(_mm256_mul_pd(_mm256_load_pd(b.frame[3 * i]), relative[0]), _mm256_mul_pd(_mm256_load_pd(b.frame[3 * i + 1]), relative[1]));
					const __m256d u     = _mm256_add_pd(_mm256_add_pd(sum01, _mm256_mul_pd(_mm256_load_pd(b.frame[3 * i + 2]), relative[2])), _mm256_load_pd(b.shift[i]));
					z[i]                = _mm256_sub_pd(rr[i], _mm256_mul_pd(rho, u));
				}
				const __m256d t         = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(z[1], z[1]), _mm256_mul_pd(z[2], z[2])));
				const __m256d cohesive  = _mm256_cmp_pd(_mm256_load_pd(b.cohesive), zero, _CMP_NEQ_OQ);
				const __m256d coulomb   = _mm256_mul_pd(_mm256_load_pd(b.mu), _mm256_max_pd(rr[0], zero));
				const __m256d shear     = _mm256_blendv_pd(coulomb, _mm256_load_pd(b.shearCap), cohesive);
				const __m256d scale     = _mm256_min_pd(_mm256_div_pd(shear, _mm256_max_pd(t, tiny)), one);
				const __m256d negTension = _mm256_xor_pd(_mm256_load_pd(b.tension), sign);
				const __m256d e0 = _mm256_div_pd(_mm256_sub_pd(rr[0], _mm256_max_pd(z[0], negTension)), rho);
				const __m256d e1 = _mm256_div_pd(_mm256_sub_pd(rr[1], _mm256_mul_pd(z[1], scale)), rho);
				const __m256d e2 = _mm256_div_pd(_mm256_sub_pd(rr[2], _mm256_mul_pd(z[2], scale)), rho);
				_mm256_storeu_pd(out + 4 * (q - first), _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(e0, e0), _mm256_mul_pd(e1, e1)), _mm256_mul_pd(e2, e2)));
			}
		}
#endif
	}

	void LawResidual::terms(const std::vector<BodyDofs>& bodies, const double* impulses, size_t begin, size_t end, double* out) const
	{
		size_t i = begin;
#ifdef BCM_AVX2_BUILDS
		if (vectorised) {
			for (; i < end && i % 4 != 0; ++i) out[i - begin] = laneTerm(blocks[i / 4], i % 4, bodies, impulses + 3 * i);
			const size_t whole = (end - i) / 4;
			blockTermsAvx2(blocks.data(), i / 4, i / 4 + whole, bodies, impulses, out + (i - begin));
			i += 4 * whole;
		}
#endif
		for (; i < end; ++i) out[i - begin] = laneTerm(blocks[i / 4], i % 4, bodies, impulses + 3 * i);
	}

	double LawResidual::sum(const std::vector<BodyDofs>& bodies, const double* impulses, size_t begin, size_t end) const
	{
		double sum = 0;
		double part[256];
		for (size_t first = begin; first < end; first += 256) {
			const size_t last = std::min(end, first + 256);
			terms(bodies, impulses, first, last, part);
			for (size_t k = 0; k < last - first; ++k) sum += part[k];
		}
		return sum;
	}

} // namespace solver
} // namespace bcm
