// Multi-block LBP features (Liao et al. 2007; Zhang et al. 2007) as
// opencv_traincascade enumerates them and cv::CascadeClassifier computes
// them. A feature is a 3 x 3 grid of blocks of bw x bh pixels at (x, y); its
// value is an 8-bit code, one bit per outer block whose pixel sum is at least
// the centre block's, in the detector's bit order:
//
//   block (row-major)  0    1    2    5    8    7    6    3
//   bit value          128  64   32   16   8    4    2    1
//
// (clockwise from the top-left block). Enumeration order: x, then y, then bw
// in 1..W/3, then bh in 1..H/3, keeping grids that fit the window; 8,464
// features for 24 x 24. Codes are categories: a weak classifier splits them
// by a 256-bit subset, not by a threshold, and no variance normalisation is
// applied (the detector has none for LBP).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace projmark::trainer {

struct LbpFeature {
  int x = 0, y = 0, bw = 0, bh = 0;  // the grid's top-left corner and one block's size
};

std::vector<LbpFeature> enumerateLbpFeatures(cv::Size window);

// A feature compiled to the 16 corner offsets of its grid in an integral sum
// table of a given row stride (in ints).
struct CompiledLbp {
  std::array<int, 16> ofs{};  // corner (i, j) of the 4 x 4 corner grid at ofs[4 * j + i]
  std::uint8_t eval(const int* sum) const {
    const int* p = sum;
    auto block = [&](int i, int j) {  // block column i, row j
      return p[ofs[4 * j + i]] - p[ofs[4 * j + i + 1]] - p[ofs[4 * (j + 1) + i]] +
             p[ofs[4 * (j + 1) + i + 1]];
    };
    const int c = block(1, 1);
    return static_cast<std::uint8_t>((block(0, 0) >= c ? 128 : 0) | (block(1, 0) >= c ? 64 : 0) |
                                     (block(2, 0) >= c ? 32 : 0) | (block(2, 1) >= c ? 16 : 0) |
                                     (block(2, 2) >= c ? 8 : 0) | (block(1, 2) >= c ? 4 : 0) |
                                     (block(0, 2) >= c ? 2 : 0) | (block(0, 1) >= c ? 1 : 0));
  }
};
CompiledLbp compileLbp(const LbpFeature& f, int stride);

// The code of `f` on the window at (x0, y0) of a CV_32S integral sum table.
std::uint8_t lbpCode(const LbpFeature& f, const cv::Mat& sum, int x0 = 0, int y0 = 0);

}  // namespace projmark::trainer
