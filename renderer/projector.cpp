#include "renderer/projector.h"

#include <algorithm>
#include <cmath>

namespace projmark {

ProjectorLight::ProjectorLight(const ProjectorModel& m, int lensPoints)
    : model_(&m),
      worldFromProjector_(m.worldFromProjector),
      projectorFromWorld_(m.worldFromProjector.inverse()),
      focal_(m.focalPx()),
      cx_(m.cxPx()),
      cy_(m.cyPx()),
      black_(1.0 / m.contrastRatio),
      invFill_(1.0 / m.fillFactor),
      halfSide_(0.5 * std::sqrt(m.fillFactor)),
      fluxPerPixel_(m.powerW / (double(m.panelWidth) * double(m.panelHeight))),
      invFocus_(1.0 / m.focusDistanceM),
      lensPoints_(std::clamp(lensPoints, 1, kMaxLensPoints)) {
  grid_.width = m.panelWidth;
  grid_.height = m.panelHeight;
  grid_.values = m.panel.empty() ? nullptr : &m.panel;
  grid_.blackLevel = black_;
  grid_.halfSide = halfSide_;
  grid_.invFill = invFill_;
  if (m.panel.empty()) return;  // all white: never black-level only
  blocksX_ = (m.panelWidth + kBlock - 1) / kBlock;
  const int blocksY = (m.panelHeight + kBlock - 1) / kBlock;
  litBlocks_.assign(std::size_t(blocksX_) * blocksY, 0);
  blockValues_.assign(std::size_t(blocksX_) * blocksY, -1.0f);
  for (int y = 0; y < m.panelHeight; ++y) {
    const float* row = m.panel.ptr<float>(y);
    std::uint8_t* blocks = &litBlocks_[std::size_t(y / kBlock) * blocksX_];
    float* values = &blockValues_[std::size_t(y / kBlock) * blocksX_];
    for (int x = 0; x < m.panelWidth; ++x) {
      if (row[x] > 0) blocks[x / kBlock] = 1;
      float& v = values[x / kBlock];
      if (y % kBlock == 0 && x % kBlock == 0)
        v = row[x];  // a block's first pixel
      else if (v != row[x])
        v = kMixedBlock;
    }
  }
}

bool ProjectorLight::uniformUnder(const PanelParallelogram& p, double grow) const {
  if (litBlocks_.empty()) return true;  // all white
  const double hx = 0.5 * (std::abs(p.e1.x()) + std::abs(p.e2.x())) + grow;
  const double hy = 0.5 * (std::abs(p.e1.y()) + std::abs(p.e2.y())) + grow;
  const ProjectorModel& m = *model_;
  // The panel's edge is an edge of the pattern.
  if (!(p.centre.x() - hx >= 0 && p.centre.y() - hy >= 0 && p.centre.x() + hx < m.panelWidth &&
        p.centre.y() + hy < m.panelHeight))
    return false;
  const int bx0 = int(p.centre.x() - hx) / kBlock, bx1 = int(p.centre.x() + hx) / kBlock;
  const int by0 = int(p.centre.y() - hy) / kBlock, by1 = int(p.centre.y() + hy) / kBlock;
  const float v = blockValues_[std::size_t(by0) * blocksX_ + bx0];
  if (v == kMixedBlock) return false;
  for (int by = by0; by <= by1; ++by)
    for (int bx = bx0; bx <= bx1; ++bx)
      if (blockValues_[std::size_t(by) * blocksX_ + bx] != v) return false;
  return true;
}

bool ProjectorLight::patternUnder(const PanelParallelogram& p, double grow) const {
  if (litBlocks_.empty()) return true;
  const double hx = 0.5 * (std::abs(p.e1.x()) + std::abs(p.e2.x())) + grow;
  const double hy = 0.5 * (std::abs(p.e1.y()) + std::abs(p.e2.y())) + grow;
  const int blocksY = int(litBlocks_.size()) / blocksX_;
  const int bx0 = std::max(0, int(std::floor(p.centre.x() - hx)) / kBlock);
  const int bx1 = std::min(blocksX_ - 1, int(std::floor(p.centre.x() + hx)) / kBlock);
  const int by0 = std::max(0, int(std::floor(p.centre.y() - hy)) / kBlock);
  const int by1 = std::min(blocksY - 1, int(std::floor(p.centre.y() + hy)) / kBlock);
  for (int by = by0; by <= by1; ++by)
    for (int bx = bx0; bx <= bx1; ++bx)
      if (litBlocks_[std::size_t(by) * blocksX_ + bx]) return true;
  return false;
}

// The panel position of x seen from lens point a (projector frame) is
// focal (a_xy / z_f + (x - a)_xy k / (x - a)_z) + c with k = 1 - a_z / z_f
// (emission()); its Jacobian in x at fixed a is
//   focal k / dz [[1, 0, -dx / dz], [0, 1, -dy / dz]],   (dx, dy, dz) = x - a.
// `a` and `ax` = x - a in the projector's frame, ax.z() > 0; `panelPx` the
// panel position of x.
PanelParallelogram ProjectorLight::parallelogram(const Eigen::Vector3d& a,
                                                 const Eigen::Vector3d& ax,
                                                 const Eigen::Vector2d& panelPx,
                                                 const PixelFootprint& fp) const {
  const double invZ = 1.0 / ax.z();
  const double s = focal_ * (1.0 - a.z() * invFocus_) * invZ;
  const double gx = ax.x() * invZ, gy = ax.y() * invZ;
  const auto& r = projectorFromWorld_.linear();
  auto map = [&](const Eigen::Vector3d& dWorld) {
    const Eigen::Vector3d d = r * dWorld;
    return Eigen::Vector2d(s * (d.x() - gx * d.z()), s * (d.y() - gy * d.z()));
  };
  PanelParallelogram p;
  p.e1 = map(fp.dpdx);
  p.e2 = map(fp.dpdy);
  // The pixel's centre: the sample sits at offset (ox, oy) pixels from it.
  p.centre = panelPx - fp.offset.x() * p.e1 - fp.offset.y() * p.e2;
  return p;
}

}  // namespace projmark
