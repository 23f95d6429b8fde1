// What the processor running the plug-in can do, for the kernels built twice (for AVX2 and for the baseline): GCC on
// x86-64 builds the AVX2 ones (BCM_AVX2_BUILDS), and processorHasAvx2() says, once per process, whether to take them.
// Neither build uses fused multiply-adds, so both give the same bits.  Pure C++.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define BCM_AVX2_BUILDS 1
#endif

namespace bcm {

inline bool processorHasAvx2()
{
#ifdef BCM_AVX2_BUILDS
	static const bool avx2 = [] {
		__builtin_cpu_init();
		return __builtin_cpu_supports("avx2") != 0;
	}();
	return avx2;
#else
	return false;
#endif
}

} // namespace bcm
