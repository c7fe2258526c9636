// AVX2 + FMA build of the centroid's inner loop (x86-64 only; chosen at run
// time by column_kernel_generic.cpp when the CPU has both). Eight pixels per
// step straight from the row into registers: converting through a buffer
// stalls on store forwarding at these row lengths.
#include <immintrin.h>

#include <cstdint>

#include "column_kernel.hpp"
#include "column_kernel_body.hpp"

namespace emask::tracker::detail {

void accumulate_columns_avx2_u8(const ColumnJob& job) noexcept;
void accumulate_columns_avx2_u16(const ColumnJob& job) noexcept;

namespace {

inline __m256 load8(const std::uint8_t* p) noexcept {
    return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}
inline __m256 load8(const std::uint16_t* p) noexcept {
    return _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))));
}

template <typename Pixel>
void columns_avx2(const ColumnJob& job) noexcept {
    // n_wide is a multiple of 8 and wide_ok says the rows hold that many pixels.
    if (!job.wide_ok || job.n_wide % 8 != 0 || job.n_wide > 128) {
        accumulate_columns_body<Pixel>(job);
        return;
    }
    constexpr int kMaxBlocks = 16;
    const int blocks = job.n_wide / 8;
    __m256 c0[kMaxBlocks], c1[kMaxBlocks], c2[kMaxBlocks], cs[kMaxBlocks];
    for (int b = 0; b < blocks; ++b) c0[b] = c1[b] = c2[b] = cs[b] = _mm256_setzero_ps();
    const int rows = job.win.height();
    for (int j = 0; j < rows; ++j) {
        const Pixel* row = reinterpret_cast<const Pixel*>(job.first_pixel + j * job.stride_bytes);
        const float w0s = job.wy[j];
        const __m256 w0 = _mm256_set1_ps(w0s);
        const __m256 w1 = _mm256_set1_ps(w0s * job.dy[j]);
        const __m256 w2 = _mm256_set1_ps(w0s * job.dy[j] * job.dy[j]);
        const __m256 brow =
            _mm256_set1_ps(static_cast<float>(job.level + job.gy * (job.win.y0 + j - job.cy)));
        for (int b = 0; b < blocks; ++b) {
            const __m256 v =
                _mm256_sub_ps(_mm256_sub_ps(load8(row + 8 * b), brow), _mm256_loadu_ps(job.ramp + 8 * b));
            c0[b] = _mm256_fmadd_ps(w0, v, c0[b]);
            c1[b] = _mm256_fmadd_ps(w1, v, c1[b]);
            c2[b] = _mm256_fmadd_ps(w2, v, c2[b]);
            cs[b] = _mm256_add_ps(cs[b], v);
        }
    }
    for (int b = 0; b < blocks; ++b) {
        _mm256_storeu_ps(job.col0 + 8 * b, c0[b]);
        _mm256_storeu_ps(job.col1 + 8 * b, c1[b]);
        _mm256_storeu_ps(job.col2 + 8 * b, c2[b]);
        _mm256_storeu_ps(job.col_sum + 8 * b, cs[b]);
    }
}

}  // namespace

void accumulate_columns_avx2_u8(const ColumnJob& job) noexcept { columns_avx2<std::uint8_t>(job); }
void accumulate_columns_avx2_u16(const ColumnJob& job) noexcept { columns_avx2<std::uint16_t>(job); }

}  // namespace emask::tracker::detail
