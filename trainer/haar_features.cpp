#include "trainer/haar_features.h"

#include <cmath>
#include <stdexcept>

namespace projmark::trainer {

namespace {

HaarFeature make(bool tilted, HaarRect a, HaarRect b, HaarRect c = {}) {
  HaarFeature f;
  f.tilted = tilted;
  f.rects = {a, b, c};
  f.count = c.weight != 0 ? 3 : 2;
  return f;
}

}  // namespace

std::vector<HaarFeature> enumerateHaarFeatures(cv::Size win, HaarMode mode) {
  // The loop nest and the order of the kinds inside it follow traincascade's
  // CvHaarEvaluator::generateFeatures, so feature i is the same feature there.
  std::vector<HaarFeature> out;
  const int W = win.width, H = win.height;
  const bool core = mode != HaarMode::Basic, all = mode == HaarMode::All;
  for (int x = 0; x < W; ++x)
    for (int y = 0; y < H; ++y)
      for (int dx = 1; dx <= W; ++dx)
        for (int dy = 1; dy <= H; ++dy) {
          if (x + dx * 2 <= W && y + dy <= H)
            out.push_back(make(false, {x, y, dx * 2, dy, -1}, {x + dx, y, dx, dy, 2}));
          if (x + dx <= W && y + dy * 2 <= H)
            out.push_back(make(false, {x, y, dx, dy * 2, -1}, {x, y + dy, dx, dy, 2}));
          if (x + dx * 3 <= W && y + dy <= H)
            out.push_back(make(false, {x, y, dx * 3, dy, -1}, {x + dx, y, dx, dy, 3}));
          if (x + dx <= W && y + dy * 3 <= H)
            out.push_back(make(false, {x, y, dx, dy * 3, -1}, {x, y + dy, dx, dy, 3}));
          if (core) {
            if (x + dx * 4 <= W && y + dy <= H)
              out.push_back(make(false, {x, y, dx * 4, dy, -1}, {x + dx, y, dx * 2, dy, 2}));
            if (x + dx <= W && y + dy * 4 <= H)
              out.push_back(make(false, {x, y, dx, dy * 4, -1}, {x, y + dy, dx, dy * 2, 2}));
          }
          if (x + dx * 2 <= W && y + dy * 2 <= H)
            out.push_back(make(false, {x, y, dx * 2, dy * 2, -1}, {x, y, dx, dy, 2},
                               {x + dx, y + dy, dx, dy, 2}));
          if (core && x + dx * 3 <= W && y + dy * 3 <= H)
            out.push_back(make(false, {x, y, dx * 3, dy * 3, -1}, {x + dx, y + dy, dx, dy, 9}));
          if (all) {
            if (x + 2 * dx <= W && y + 2 * dx + dy <= H && x - dy >= 0)
              out.push_back(make(true, {x, y, dx * 2, dy, -1}, {x, y, dx, dy, 2}));
            if (x + dx <= W && y + dx + 2 * dy <= H && x - 2 * dy >= 0)
              out.push_back(make(true, {x, y, dx, 2 * dy, -1}, {x, y, dx, dy, 2}));
            if (x + 3 * dx <= W && y + 3 * dx + dy <= H && x - dy >= 0)
              out.push_back(make(true, {x, y, dx * 3, dy, -1}, {x + dx, y + dx, dx, dy, 3}));
            if (x + dx <= W && y + dx + 3 * dy <= H && x - 3 * dy >= 0)
              out.push_back(make(true, {x, y, dx, 3 * dy, -1}, {x - dy, y + dy, dx, dy, 3}));
            if (x + 4 * dx <= W && y + 4 * dx + dy <= H && x - dy >= 0)
              out.push_back(make(true, {x, y, dx * 4, dy, -1}, {x + dx, y + dx, dx * 2, dy, 2}));
            if (x + dx <= W && y + dx + 4 * dy <= H && x - 4 * dy >= 0)
              out.push_back(make(true, {x, y, dx, 4 * dy, -1}, {x - dy, y + dy, dx, 2 * dy, 2}));
          }
        }
  return out;
}

CompiledFeature compileFeature(const HaarFeature& f, int stride) {
  CompiledFeature c;
  c.tilted = f.tilted;
  c.count = f.count;
  for (int k = 0; k < f.count; ++k) {
    const HaarRect& r = f.rects[k];
    c.weight[k] = r.weight;
    int* o = &c.ofs[4 * k];
    if (!f.tilted) {
      o[0] = r.x + stride * r.y;
      o[1] = r.x + r.w + stride * r.y;
      o[2] = r.x + stride * (r.y + r.h);
      o[3] = r.x + r.w + stride * (r.y + r.h);
    } else {
      o[0] = r.x + stride * r.y;
      o[1] = r.x - r.h + stride * (r.y + r.h);
      o[2] = r.x + r.w + stride * (r.y + r.w);
      o[3] = r.x + r.w - r.h + stride * (r.y + r.w + r.h);
    }
  }
  return c;
}

float haarRawValue(const HaarFeature& f, const IntegralImages& ii, int x0, int y0) {
  const int stride = ii.sum.cols;
  CompiledFeature c = compileFeature(f, stride);
  const int* s = ii.sum.ptr<int>(y0) + x0;
  const int* t = ii.tilted.ptr<int>(y0) + x0;
  return c.eval(s, t);
}

WindowNorm windowNormAt(const int* sum, const double* sq, int stride, cv::Size window) {
  const int w = window.width - 2, h = window.height - 2;
  const int p0 = stride + 1, p1 = stride + 1 + w, p2 = stride * (1 + h) + 1,
            p3 = stride * (1 + h) + 1 + w;
  const int valsum = sum[p0] - sum[p1] - sum[p2] + sum[p3];
  // The detector sums squares in 32-bit unsigned integers; every window we
  // handle fits (255^2 * area < 2^32 for windows up to ~256x256).
  const auto valsqsum = static_cast<unsigned>(sq[p0] - sq[p1] - sq[p2] + sq[p3]);
  const double area = static_cast<double>(w) * h;
  double nf = area * valsqsum - static_cast<double>(valsum) * valsum;
  WindowNorm out;
  if (nf > 0.) {
    nf = std::sqrt(nf);
    out.factor = static_cast<float>(1. / nf);
    out.sampleFactor = out.factor;
    out.passes = area * out.factor < 1e-1;
  }
  return out;
}

WindowNorm windowNorm(const IntegralImages& ii, cv::Size window, int x0, int y0) {
  return windowNormAt(ii.sum.ptr<int>(y0) + x0, ii.sqsum.ptr<double>(y0) + x0, ii.sum.cols, window);
}

}  // namespace projmark::trainer
