#include "trainer/integral.h"

#include <stdexcept>
#include <vector>

namespace projmark::trainer {

IntegralImages computeIntegrals(const cv::Mat& image) {
  if (image.type() != CV_8UC1) throw std::invalid_argument("computeIntegrals: expected CV_8UC1");
  const int W = image.cols, H = image.rows;
  IntegralImages out;
  out.sum = cv::Mat::zeros(H + 1, W + 1, CV_32SC1);
  out.sqsum = cv::Mat::zeros(H + 1, W + 1, CV_64FC1);
  out.tilted = cv::Mat::zeros(H + 1, W + 1, CV_32SC1);
  for (int y = 0; y < H; ++y) {
    const unsigned char* row = image.ptr<unsigned char>(y);
    const int* sPrev = out.sum.ptr<int>(y);
    int* s = out.sum.ptr<int>(y + 1);
    const double* qPrev = out.sqsum.ptr<double>(y);
    double* q = out.sqsum.ptr<double>(y + 1);
    int rowSum = 0;
    double rowSq = 0;
    for (int x = 0; x < W; ++x) {
      rowSum += row[x];
      rowSq += static_cast<double>(row[x]) * row[x];
      s[x + 1] = sPrev[x + 1] + rowSum;
      q[x + 1] = qPrev[x + 1] + rowSq;
    }
  }
  // Tilted: T(X,Y) = T(X-1,Y-1) + T(X+1,Y-1) - T(X,Y-2) + I(X-1,Y-1) + I(X-1,Y-2).
  // The triangles of the border columns reach outside the image, so the
  // recurrence runs over columns padded by H+1 on both sides (pixels there are 0).
  const int pad = H + 1;
  const int PW = W + 1 + 2 * pad;
  std::vector<int> t(static_cast<std::size_t>(H + 1) * PW, 0);
  auto T = [&](int X, int Y) -> int& { return t[static_cast<std::size_t>(Y) * PW + X + pad]; };
  auto I = [&](int x, int y) -> int {
    return (x >= 0 && x < W && y >= 0 && y < H) ? image.at<unsigned char>(y, x) : 0;
  };
  for (int Y = 1; Y <= H; ++Y)
    for (int X = -pad + 1; X < W + 1 + pad - 1; ++X) {
      int v = T(X - 1, Y - 1) + T(X + 1, Y - 1) + I(X - 1, Y - 1) + I(X - 1, Y - 2);
      if (Y >= 2) v -= T(X, Y - 2);
      T(X, Y) = v;
    }
  for (int Y = 0; Y <= H; ++Y)
    for (int X = 0; X <= W; ++X) out.tilted.at<int>(Y, X) = T(X, Y);
  return out;
}

}  // namespace projmark::trainer
