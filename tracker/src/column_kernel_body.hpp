// The body of accumulate_columns, included by each ISA's translation unit
// (column_kernel_generic.cpp, column_kernel_avx2.cpp). It sits in an unnamed
// namespace and calls no shared inline function or library template, so the
// two builds cannot be merged by the linker (one-definition rule).
#pragma once

#include "column_kernel.hpp"

namespace {

template <typename Pixel>
void accumulate_columns_body(const emask::tracker::detail::ColumnJob& job) noexcept {
    const int n = job.win.width();
    const int n_pad = job.n_pad;
    float* __restrict col0 = job.col0;
    float* __restrict col1 = job.col1;
    float* __restrict col2 = job.col2;
    float* __restrict col_sum = job.col_sum;
    float* __restrict buf = job.buf;
    const float* __restrict ramp = job.ramp;
    for (int i = 0; i < n_pad; ++i) {
        col0[i] = 0.0f;
        col1[i] = 0.0f;
        col2[i] = 0.0f;
        col_sum[i] = 0.0f;
    }
    if (!job.wide_ok)
        for (int i = n; i < n_pad; ++i) buf[i] = 0.0f;  // padding columns: no light
    const int rows = job.win.height();
    for (int j = 0; j < rows; ++j) {
        const Pixel* row = reinterpret_cast<const Pixel*>(job.first_pixel + j * job.stride_bytes);
        const float w0 = job.wy[j];
        const float w1 = w0 * job.dy[j];
        const float w2 = w1 * job.dy[j];
        const float brow = static_cast<float>(job.level + job.gy * (job.win.y0 + j - job.cy));
        // Whole vectors when the row allows (pixels past the window are
        // converted, inside the row, and never reduced by the caller).
        const int convert = job.wide_ok ? job.n_wide : n;
        for (int i = 0; i < convert; ++i) buf[i] = static_cast<float>(row[i]);
        for (int i = 0; i < n_pad; ++i) buf[i] -= brow + ramp[i];
        for (int i = 0; i < n_pad; ++i) {
            const float v = buf[i];
            col0[i] += w0 * v;
            col1[i] += w1 * v;
            col2[i] += w2 * v;
            col_sum[i] += v;
        }
    }
}

}  // namespace
