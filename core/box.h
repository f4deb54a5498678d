// Axis-aligned boxes in COCO convention: [x, y, w, h] in pixels, (0, 0) the
// top-left corner of the top-left pixel, so a box covering pixel columns
// 10..19 is x = 10, w = 10. Pure geometry, no I/O.
#pragma once

#include <algorithm>

namespace projmark {

struct Box {
  double x = 0, y = 0, w = 0, h = 0;

  double right() const { return x + w; }
  double bottom() const { return y + h; }
  double area() const { return std::max(0.0, w) * std::max(0.0, h); }
  bool operator==(const Box&) const = default;
};

// The overlap of two boxes (zero width/height when they are disjoint).
inline Box intersect(const Box& a, const Box& b) {
  double x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  double x1 = std::min(a.right(), b.right()), y1 = std::min(a.bottom(), b.bottom());
  return {x0, y0, std::max(0.0, x1 - x0), std::max(0.0, y1 - y0)};
}

inline double intersectionArea(const Box& a, const Box& b) {
  return intersect(a, b).area();
}

inline double iou(const Box& a, const Box& b) {
  double inter = intersectionArea(a, b);
  double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// `b` grown by `d` on every side (shrunk for d < 0; never below zero size).
inline Box inflate(const Box& b, double d) {
  Box r{b.x - d, b.y - d, b.w + 2 * d, b.h + 2 * d};
  if (r.w < 0) {
    r.x += r.w / 2;
    r.w = 0;
  }
  if (r.h < 0) {
    r.y += r.h / 2;
    r.h = 0;
  }
  return r;
}

// True if `inner` lies inside `outer` allowing `tolerance` pixels on each side.
inline bool containsBox(const Box& outer, const Box& inner, double tolerance) {
  return inner.x >= outer.x - tolerance && inner.y >= outer.y - tolerance &&
         inner.right() <= outer.right() + tolerance && inner.bottom() <= outer.bottom() + tolerance;
}

}  // namespace projmark
