// SIMD lanes of floats for the packet kernel (packet_kernel.inl): one type per instruction set, each with
// the same small interface. Every operation reproduces, lane by lane, a scalar expression of the library
// bit for bit (IEEE single precision, no fused multiply-add, the same operand order in min and max, whose
// results differ for signed zeros and NaN when swapped). Internal to native/src.
#pragma once

#include <cmath>
#include <cstdint>

// CELBOUND_PORTABLE_LANES builds the portable lanes alone, as on a processor without SSE2 (for tests).
#if (defined(__SSE2__) || defined(_M_X64)) && !defined(CELBOUND_PORTABLE_LANES)
#include <emmintrin.h>
#define CELBOUND_LANES_SSE2 1
#endif

// AVX2 code is compiled for x86-64 with GCC or clang through a target attribute and runs after a CPU check;
// the rest of the library keeps the baseline instruction set.
#if defined(CELBOUND_LANES_SSE2) && (defined(__GNUC__) || defined(__clang__)) && !defined(CELBOUND_NO_AVX2)
#include <immintrin.h>
#define CELBOUND_LANES_AVX2 1
#if defined(__clang__)
#define CELBOUND_AVX2_BEGIN _Pragma("clang attribute push(__attribute__((target(\"avx2\"))), apply_to = function)")
#define CELBOUND_AVX2_END _Pragma("clang attribute pop")
#else
#define CELBOUND_AVX2_BEGIN _Pragma("GCC push_options") _Pragma("GCC target(\"avx2\")")
#define CELBOUND_AVX2_END _Pragma("GCC pop_options")
#endif
#endif

namespace celbound::lanes {

// The interface (V stands for a lane type; F its vector, M its comparison mask):
//   V::width                     lanes per vector
//   V::load(p), V::store(p, a)   width floats at p (aligned to 4 * width bytes)
//   V::splat(x)                  x in every lane
//   V::add, V::sub, V::mul, V::div   a + b, a - b, a * b, a / b
//   V::sqrt(a)                   std::sqrt(a) (correctly rounded, as IEEE requires)
//   V::glm_min(x, y)             glm::min(x, y) = (y < x) ? y : x
//   V::glm_max(x, y)             glm::max(x, y) = (x < y) ? y : x
//   V::std_min(a, b)             std::min(a, b) = (b < a) ? b : a
//   V::std_max(a, b)             std::max(a, b) = (a < b) ? b : a
//   V::le, V::lt, V::eq, V::gt   comparison masks of (a, b) (false for NaN)
//   V::both(m, n), V::either(m, n)  m && n, m || n
//   V::bits(m)                   bit i set where lane i is true
//   V::select(m, a, b)           m ? a : b
//   V::abs(a), V::neg(a)         |a| (the sign bit cleared), -a (the sign bit flipped)
//   V::signed_like(a, x)         |a| with the sign bit of x (std::copysign)

// Plain C++: four floats in an array (compilers vectorise what they can). Compiled everywhere.
struct Portable {
    static constexpr int width = 4;
    struct F {
        float v[4];
    };
    using M = unsigned;
    static F load(const float* p) { return F{{p[0], p[1], p[2], p[3]}}; }
    static void store(float* p, F a) {
        for (int i = 0; i < 4; ++i) p[i] = a.v[i];
    }
    static F splat(float x) { return F{{x, x, x, x}}; }
    template <class Op>
    static F map(F a, F b, Op op) {
        F r;
        for (int i = 0; i < 4; ++i) r.v[i] = op(a.v[i], b.v[i]);
        return r;
    }
    static F add(F a, F b) {
        return map(a, b, [](float x, float y) { return x + y; });
    }
    static F sub(F a, F b) {
        return map(a, b, [](float x, float y) { return x - y; });
    }
    static F div(F a, F b) {
        return map(a, b, [](float x, float y) { return x / y; });
    }
    static F sqrt(F a) {
        return map(a, a, [](float x, float) { return std::sqrt(x); });
    }
    static F mul(F a, F b) {
        return map(a, b, [](float x, float y) { return x * y; });
    }
    static F glm_min(F a, F b) {
        return map(a, b, [](float x, float y) { return (y < x) ? y : x; });
    }
    static F glm_max(F a, F b) {
        return map(a, b, [](float x, float y) { return (x < y) ? y : x; });
    }
    static F std_min(F a, F b) {
        return map(a, b, [](float x, float y) { return (y < x) ? y : x; });
    }
    static F std_max(F a, F b) {
        return map(a, b, [](float x, float y) { return (x < y) ? y : x; });
    }
    static M le(F a, F b) {
        M m = 0;
        for (int i = 0; i < 4; ++i) m |= (a.v[i] <= b.v[i] ? 1u : 0u) << i;
        return m;
    }
    static M lt(F a, F b) {
        M m = 0;
        for (int i = 0; i < 4; ++i) m |= (a.v[i] < b.v[i] ? 1u : 0u) << i;
        return m;
    }
    static M eq(F a, F b) {
        M m = 0;
        for (int i = 0; i < 4; ++i) m |= (a.v[i] == b.v[i] ? 1u : 0u) << i;
        return m;
    }
    static M gt(F a, F b) { return lt(b, a); }
    static M both(M m, M n) { return m & n; }
    static M either(M m, M n) { return m | n; }
    static unsigned bits(M m) { return m; }
    static F select(M m, F a, F b) {
        F r;
        for (int i = 0; i < 4; ++i) r.v[i] = (m >> i) & 1u ? a.v[i] : b.v[i];
        return r;
    }
    static F abs(F a) {
        return map(a, a, [](float x, float) { return std::fabs(x); });
    }
    static F neg(F a) {
        return map(a, a, [](float x, float) { return -x; });
    }
    static F signed_like(F a, F x) {
        return map(a, x, [](float y, float z) { return std::copysign(y, z); });
    }
};

#if defined(CELBOUND_LANES_SSE2)
// SSE2, four lanes: the x86-64 baseline. MINPS(a, b) and MAXPS(a, b) return b unless a < b (a > b): the
// scalar expressions above with their operands in that order.
struct Sse2 {
    static constexpr int width = 4;
    using F = __m128;
    using M = __m128;
    static F load(const float* p) { return _mm_load_ps(p); }
    static void store(float* p, F a) { _mm_store_ps(p, a); }
    static F splat(float x) { return _mm_set1_ps(x); }
    static F add(F a, F b) { return _mm_add_ps(a, b); }
    static F sub(F a, F b) { return _mm_sub_ps(a, b); }
    static F mul(F a, F b) { return _mm_mul_ps(a, b); }
    static F div(F a, F b) { return _mm_div_ps(a, b); }
    static F sqrt(F a) { return _mm_sqrt_ps(a); }
    static F glm_min(F x, F y) { return _mm_min_ps(y, x); }
    static F glm_max(F x, F y) { return _mm_max_ps(y, x); }
    static F std_min(F a, F b) { return _mm_min_ps(b, a); }
    static F std_max(F a, F b) { return _mm_max_ps(b, a); }
    static M le(F a, F b) { return _mm_cmple_ps(a, b); }
    static M lt(F a, F b) { return _mm_cmplt_ps(a, b); }
    static M eq(F a, F b) { return _mm_cmpeq_ps(a, b); }
    static M gt(F a, F b) { return _mm_cmpgt_ps(a, b); }
    static M both(M m, M n) { return _mm_and_ps(m, n); }
    static M either(M m, M n) { return _mm_or_ps(m, n); }
    static unsigned bits(M m) { return static_cast<unsigned>(_mm_movemask_ps(m)); }
    static F select(M m, F a, F b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); }
    static F abs(F a) { return _mm_andnot_ps(_mm_set1_ps(-0.0f), a); }
    static F neg(F a) { return _mm_xor_ps(_mm_set1_ps(-0.0f), a); }
    static F signed_like(F a, F x) {
        const F sign = _mm_set1_ps(-0.0f);
        return _mm_or_ps(_mm_andnot_ps(sign, a), _mm_and_ps(sign, x));
    }
};
#endif

// The four lanes of the baseline instruction set (no CPU check): SSE2 where it is there, else portable.
#if defined(CELBOUND_LANES_SSE2)
using Baseline = Sse2;
#else
using Baseline = Portable;
#endif

}  // namespace celbound::lanes

#if defined(CELBOUND_LANES_AVX2)
CELBOUND_AVX2_BEGIN
namespace celbound::lanes {
// AVX2, eight lanes (the same semantics as Sse2); only ever called from code compiled for AVX2.
struct Avx2 {
    static constexpr int width = 8;
    using F = __m256;
    using M = __m256;
    static F load(const float* p) { return _mm256_load_ps(p); }
    static void store(float* p, F a) { _mm256_store_ps(p, a); }
    static F splat(float x) { return _mm256_set1_ps(x); }
    static F add(F a, F b) { return _mm256_add_ps(a, b); }
    static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
    static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
    static F div(F a, F b) { return _mm256_div_ps(a, b); }
    static F sqrt(F a) { return _mm256_sqrt_ps(a); }
    static F glm_min(F x, F y) { return _mm256_min_ps(y, x); }
    static F glm_max(F x, F y) { return _mm256_max_ps(y, x); }
    static F std_min(F a, F b) { return _mm256_min_ps(b, a); }
    static F std_max(F a, F b) { return _mm256_max_ps(b, a); }
    static M le(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
    static M lt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
    static M eq(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_EQ_OQ); }
    static M gt(F a, F b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
    static M both(M m, M n) { return _mm256_and_ps(m, n); }
    static M either(M m, M n) { return _mm256_or_ps(m, n); }
    static unsigned bits(M m) { return static_cast<unsigned>(_mm256_movemask_ps(m)); }
    static F select(M m, F a, F b) { return _mm256_blendv_ps(b, a, m); }
    static F abs(F a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a); }
    static F neg(F a) { return _mm256_xor_ps(_mm256_set1_ps(-0.0f), a); }
    static F signed_like(F a, F x) {
        const F sign = _mm256_set1_ps(-0.0f);
        return _mm256_or_ps(_mm256_andnot_ps(sign, a), _mm256_and_ps(sign, x));
    }
};
}  // namespace celbound::lanes
CELBOUND_AVX2_END
#endif
