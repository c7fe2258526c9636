// The centroid's inner loop: background-subtracted pixels of a window,
// weighted by the y weights and folded into per-column sums. It is most of a
// pass's work, so it is compiled twice on x86-64 (baseline SSE2 and
// AVX2+FMA) and the fastest one the CPU supports is chosen once, at run time.
#pragma once

#include <cstddef>
#include <cstdint>

#include "window.hpp"

namespace emask::tracker::detail {

struct ColumnJob {
    Window win;
    // The window's first pixel and the row stride (raw, so that the AVX2
    // translation unit uses no inline function shared with the baseline one).
    const std::uint8_t* first_pixel = nullptr;
    std::ptrdiff_t stride_bytes = 0;
    int n_pad = 0;                // columns computed: win.width() rounded up to 4
    int n_wide = 0;               // pixels read per row when wide_ok (a multiple of 8)
    bool wide_ok = false;         // the row has n_wide pixels from win.x0 (else exactly win.width() are read)
    const float* wy = nullptr;    // y weights, per window row
    const float* dy = nullptr;    // y offsets from the estimate, per window row
    const float* ramp = nullptr;  // background x ramp, per column (max(n_pad, n_wide))
    double level = 0, gy = 0, cy = 0;  // background plane: level + gy (y - cy) + ramp
    float* buf = nullptr;              // scratch, >= n_wide + 16 floats
    // Outputs, max(n_pad, n_wide) each, overwritten (entries past the window are junk): sum_y w(y) v, w(y) dy
    // v, w(y) dy^2 v, and v.
    float* col0 = nullptr;
    float* col1 = nullptr;
    float* col2 = nullptr;
    float* col_sum = nullptr;
};

// Pixel is std::uint8_t or std::uint16_t.
template <typename Pixel>
void accumulate_columns(const ColumnJob& job) noexcept;

// Which build runs: "avx2" or "baseline". Tests can force the baseline build
// (to check that both agree); returns the previous setting. Not for real-time use.
const char* column_kernel_name() noexcept;
bool force_baseline_column_kernel(bool force) noexcept;

}  // namespace emask::tracker::detail
