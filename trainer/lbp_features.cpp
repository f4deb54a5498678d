#include "trainer/lbp_features.h"

namespace projmark::trainer {

std::vector<LbpFeature> enumerateLbpFeatures(cv::Size win) {
  std::vector<LbpFeature> out;
  for (int x = 0; x < win.width; ++x)
    for (int y = 0; y < win.height; ++y)
      for (int bw = 1; bw <= win.width / 3; ++bw)
        for (int bh = 1; bh <= win.height / 3; ++bh)
          if (x + 3 * bw <= win.width && y + 3 * bh <= win.height) out.push_back({x, y, bw, bh});
  return out;
}

CompiledLbp compileLbp(const LbpFeature& f, int stride) {
  CompiledLbp c;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) c.ofs[4 * j + i] = (f.y + j * f.bh) * stride + f.x + i * f.bw;
  return c;
}

std::uint8_t lbpCode(const LbpFeature& f, const cv::Mat& sum, int x0, int y0) {
  CV_Assert(sum.type() == CV_32SC1);
  return compileLbp(f, static_cast<int>(sum.step1())).eval(sum.ptr<int>(y0) + x0);
}

}  // namespace projmark::trainer
