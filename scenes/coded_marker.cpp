#include "scenes/coded_marker.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace projmark {
namespace {

constexpr std::uint32_t kMask = (1u << kCodedMarkerBits) - 1u;

std::uint32_t rotateLeft(std::uint32_t w, int k) {
  k %= kCodedMarkerBits;
  if (k == 0) return w & kMask;
  return ((w << k) | (w >> (kCodedMarkerBits - k))) & kMask;
}

// Longest cyclic run of equal bits.
int longestCyclicRun(std::uint32_t w) {
  int best = 0;
  for (int start = 0; start < kCodedMarkerBits; ++start) {
    int bit = (w >> start) & 1u;
    int run = 0;
    while (run < kCodedMarkerBits &&
           (((w >> ((start + run) % kCodedMarkerBits)) & 1u) == static_cast<unsigned>(bit)))
      ++run;
    best = std::max(best, run);
  }
  return best;
}

// The table of canonical words, built once.
const std::vector<std::uint32_t>& codeTable() {
  static const std::vector<std::uint32_t> table = [] {
    std::vector<std::uint32_t> t;
    for (std::uint32_t w = 1; w < kMask; ++w) {
      if (canonicalRotation(w) != w) continue;
      if (longestCyclicRun(w) > kCodedMarkerMaxRun) continue;
      t.push_back(w);
    }
    return t;
  }();
  return table;
}

}  // namespace

std::uint32_t canonicalRotation(std::uint32_t code) {
  code &= kMask;
  std::uint32_t best = code;
  for (int k = 1; k < kCodedMarkerBits; ++k) best = std::min(best, rotateLeft(code, k));
  return best;
}

int codedMarkerIdCount() {
  return static_cast<int>(codeTable().size());
}

std::uint32_t codedMarkerCode(int id) {
  const auto& t = codeTable();
  if (id < 0 || id >= static_cast<int>(t.size()))
    throw std::out_of_range("coded marker id " + std::to_string(id) + " outside [0, " +
                            std::to_string(t.size()) + ")");
  return t[static_cast<std::size_t>(id)];
}

std::optional<int> codedMarkerIdFromCode(std::uint32_t code) {
  if (code > kMask) return std::nullopt;
  const auto& t = codeTable();
  std::uint32_t c = canonicalRotation(code);
  auto it = std::lower_bound(t.begin(), t.end(), c);
  if (it == t.end() || *it != c) return std::nullopt;
  return static_cast<int>(it - t.begin());
}

bool codedMarkerInside(std::uint32_t code, double x, double y) {
  double r2 = x * x + y * y;
  if (r2 <= kCodedDotRadius * kCodedDotRadius) return true;
  if (r2 < kCodedRingInner * kCodedRingInner || r2 > 1.0) return false;
  // Counter-clockwise in the image: y points down, so the angle uses -y.
  double a = std::atan2(-y, x);
  if (a < 0) a += 2 * std::numbers::pi;
  int sector = static_cast<int>(a / (2 * std::numbers::pi) * kCodedMarkerBits);
  sector = std::clamp(sector, 0, kCodedMarkerBits - 1);
  return (code >> sector) & 1u;
}

}  // namespace projmark
