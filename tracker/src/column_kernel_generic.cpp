// Baseline build of the centroid's inner loop (every target), and the
// run-time choice of the fastest build this CPU supports.
#include <cstdint>

#include "column_kernel.hpp"
#include "column_kernel_body.hpp"

namespace emask::tracker::detail {

#if defined(EMASK_TRACKER_AVX2_KERNEL)
// Defined in column_kernel_avx2.cpp (compiled with -mavx2 -mfma).
void accumulate_columns_avx2_u8(const ColumnJob& job) noexcept;
void accumulate_columns_avx2_u16(const ColumnJob& job) noexcept;

#endif

namespace {
#if defined(EMASK_TRACKER_AVX2_KERNEL)
const bool kCpuHasAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
const bool kCpuHasAvx2 = false;
#endif
bool g_use_avx2 = kCpuHasAvx2;
}  // namespace

const char* column_kernel_name() noexcept { return g_use_avx2 ? "avx2" : "baseline"; }

bool force_baseline_column_kernel(bool force) noexcept {
    const bool was = !g_use_avx2;
    g_use_avx2 = kCpuHasAvx2 && !force;
    return was;
}

template <>
void accumulate_columns<std::uint8_t>(const ColumnJob& job) noexcept {
#if defined(EMASK_TRACKER_AVX2_KERNEL)
    if (g_use_avx2) return accumulate_columns_avx2_u8(job);
#endif
    accumulate_columns_body<std::uint8_t>(job);
}

template <>
void accumulate_columns<std::uint16_t>(const ColumnJob& job) noexcept {
#if defined(EMASK_TRACKER_AVX2_KERNEL)
    if (g_use_avx2) return accumulate_columns_avx2_u16(job);
#endif
    accumulate_columns_body<std::uint16_t>(job);
}

}  // namespace emask::tracker::detail
