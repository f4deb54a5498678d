#include "assets/tools/sheet_textures.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/tools/gltf_writer.h"
#include "core/atomic_file.h"
#include "core/math.h"
#include "core/rng.h"

namespace projmark::assets {
namespace {

// Linear [0, 1] to sRGB-encoded [0, 1].
double linearToSrgb(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

// White noise smoothed by a periodic Gaussian (DFT wrap: the tile repeats),
// scaled to unit standard deviation.
cv::Mat periodicNoise(Rng& rng, int n, double sigmaX, double sigmaY) {
  cv::Mat w(n, n, CV_32F);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) w.at<float>(y, x) = float(rng.uniform() - 0.5);
  cv::Mat f;
  cv::dft(w, f, cv::DFT_COMPLEX_OUTPUT);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double kx = 2 * kPi * (x <= n / 2 ? x : x - n) / n;
      const double ky = 2 * kPi * (y <= n / 2 ? y : y - n) / n;
      const float g =
          float(std::exp(-0.5 * (kx * kx * sigmaX * sigmaX + ky * ky * sigmaY * sigmaY)));
      f.at<cv::Vec2f>(y, x) *= g;
    }
  cv::Mat out;
  cv::idft(f, out, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  out = (out - mean[0]) / std::max(sd[0], 1e-12);
  return out;
}

// Shortest periodic offset from a to b on a ring of n texels.
double wrapDelta(double d, int n) {
  d = std::fmod(d, double(n));
  if (d > 0.5 * n) d -= n;
  if (d < -0.5 * n) d += n;
  return d;
}

// Calls f(x, y, dx, dy) for every texel within radius r of (cx, cy), wrapped.
template <class F>
void around(int n, double cx, double cy, double r, F f) {
  const int r0 = int(std::ceil(r));
  for (int dy = -r0; dy <= r0; ++dy)
    for (int dx = -r0; dx <= r0; ++dx) {
      const double ox = std::floor(cx) + dx - cx + 0.5, oy = std::floor(cy) + dy - cy + 0.5;
      if (ox * ox + oy * oy > r * r) continue;
      const int x = ((int(std::floor(cx)) + dx) % n + n) % n;
      const int y = ((int(std::floor(cy)) + dy) % n + n) % n;
      f(x, y, ox, oy);
    }
}

// Central differences with wrap-around (the tile repeats): d/dx and d/dy
// per texel.
void periodicGradient(const cv::Mat& h, cv::Mat& gx, cv::Mat& gy) {
  const int n = h.rows;
  gx.create(n, n, CV_32F);
  gy.create(n, n, CV_32F);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      gx.at<float>(y, x) = 0.5f * (h.at<float>(y, (x + 1) % n) - h.at<float>(y, (x + n - 1) % n));
      gy.at<float>(y, x) = 0.5f * (h.at<float>((y + 1) % n, x) - h.at<float>((y + n - 1) % n, x));
    }
}

}  // namespace

SheetTextures makeSheetTextures(const SheetTextureSpec& s) {
  if (s.sizePx < 64 || s.sizePx > 4096)
    throw std::invalid_argument("size_px must be in [64, 4096]");
  if (!(s.texelMm > 0)) throw std::invalid_argument("texel_mm must be > 0");
  const int n = s.sizePx;
  const double mm = 1.0 / s.texelMm;  // texels per mm
  Rng rng({s.seed, 0x5EE7ull});
  // Working maps (linear): albedo, roughness, metallic, height (mm), anisotropy strength.
  cv::Mat albedo(n, n, CV_32F, cv::Scalar(s.baseAlbedo));
  cv::Mat rough(n, n, CV_32F, cv::Scalar(s.roughness));
  cv::Mat metal(n, n, CV_32F, cv::Scalar(1.0));
  cv::Mat aniso(n, n, CV_32F, cv::Scalar(s.brushStrength));

  // Rolling/brushing streaks: long along u (x), narrow across.
  cv::Mat streak = periodicNoise(rng, n, 40.0 * mm, 0.15 * mm);
  rough += streak * (s.brushStreaks * s.roughness);
  aniso += streak * (0.2 * s.brushStrength);
  albedo += streak * (0.02 * s.baseAlbedo);

  // Orange peel: a smooth height field whose slopes have the given rms.
  cv::Mat height = periodicNoise(rng, n, s.orangePeelMm * mm, s.orangePeelMm * mm);
  {
    cv::Mat gx, gy;
    periodicGradient(height, gx, gy);
    cv::Scalar m, sx, sy;
    cv::meanStdDev(gx, m, sx);
    cv::meanStdDev(gy, m, sy);
    const double rms = std::sqrt(sx[0] * sx[0] + sy[0] * sy[0]);  // mm/texel per unit height
    height *= float(s.orangePeelSlope * s.texelMm / std::max(rms, 1e-12));  // height in mm
  }

  // Galvanised spangle: Voronoi cells, each its own roughness and albedo.
  if (s.spangleMm > 0) {
    const double cell = s.spangleMm * mm;
    const int cells = std::max(1, int(double(n) * n / (cell * cell)));
    std::vector<cv::Point2d> seeds(static_cast<std::size_t>(cells));
    std::vector<double> dr(seeds.size()), da(seeds.size());
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      seeds[i] = {rng.uniform() * n, rng.uniform() * n};
      dr[i] = (2 * rng.uniform() - 1) * s.spangleContrast;
      da[i] = (2 * rng.uniform() - 1) * s.spangleContrast * 0.5;
    }
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        double best = 1e300;
        std::size_t k = 0;
        for (std::size_t i = 0; i < seeds.size(); ++i) {
          const double ddx = wrapDelta(x + 0.5 - seeds[i].x, n),
                       ddy = wrapDelta(y + 0.5 - seeds[i].y, n);
          const double d2 = ddx * ddx + ddy * ddy;
          if (d2 < best) {
            best = d2;
            k = i;
          }
        }
        rough.at<float>(y, x) += float(dr[k]);
        albedo.at<float>(y, x) *= float(1 + da[k]);
      }
  }

  // Scratches: straight grooves 0.05-0.15 mm wide, 5-40 mm long, rough and
  // slightly dark, any direction.
  for (int i = 0; i < s.scratches; ++i) {
    const double x0 = rng.uniform() * n, y0 = rng.uniform() * n, ang = rng.uniform() * kPi;
    const double len = (5 + 35 * rng.uniform()) * mm,
                 half = std::max(0.5, 0.5 * (0.05 + 0.1 * rng.uniform()) * mm);
    const double depth = 0.005 + 0.01 * rng.uniform();  // mm
    for (double t = 0; t < len; t += 0.5)
      around(n, x0 + t * std::cos(ang), y0 + t * std::sin(ang), half + 0.5,
             [&](int x, int y, double, double) {
               rough.at<float>(y, x) = std::max(rough.at<float>(y, x), float(s.roughness + 0.3));
               albedo.at<float>(y, x) = float(0.85 * s.baseAlbedo);
               height.at<float>(y, x) = std::min(height.at<float>(y, x), float(-depth));
               aniso.at<float>(y, x) = 0;
             });
  }
  // Dust: small diffuse specks (dielectric, bright, very rough).
  for (int i = 0; i < s.dustSpots; ++i) {
    const double r = std::max(0.6, (0.05 + 0.15 * rng.uniform()) * mm);
    const double a = 0.6 + 0.3 * rng.uniform();
    around(n, rng.uniform() * n, rng.uniform() * n, r, [&](int x, int y, double, double) {
      metal.at<float>(y, x) = 0;
      rough.at<float>(y, x) = 0.95f;
      albedo.at<float>(y, x) = float(a);
      aniso.at<float>(y, x) = 0;
    });
  }
  // Oil films: smoother (the film fills the roughness) and darker, soft edge.
  for (int i = 0; i < s.oilSpots; ++i) {
    const double r = (1.5 + 3.5 * rng.uniform()) * mm;
    around(n, rng.uniform() * n, rng.uniform() * n, r, [&](int x, int y, double dx, double dy) {
      const double w = 1 - std::sqrt(dx * dx + dy * dy) / r;  // 0 at the edge
      const double k = std::min(1.0, 3 * w);
      rough.at<float>(y, x) = float((1 - k) * rough.at<float>(y, x) + k * 0.5 * s.roughness);
      albedo.at<float>(y, x) *= float(1 - 0.25 * k);
      aniso.at<float>(y, x) *= float(1 - 0.8 * k);
    });
  }
  // Fingerprints: elliptical ridge loops 0.45 mm apart in a 10 x 15 mm oval;
  // the ridges' residue is rough and dielectric-ish.
  for (int i = 0; i < s.fingerprints; ++i) {
    const double cx = rng.uniform() * n, cy = rng.uniform() * n, ang = rng.uniform() * kPi;
    const double ra = 5 * mm, rb = 7.5 * mm, pitch = 0.45 * mm;
    around(n, cx, cy, rb, [&](int x, int y, double dx, double dy) {
      const double u = (dx * std::cos(ang) + dy * std::sin(ang)) / ra;
      const double v = (-dx * std::sin(ang) + dy * std::cos(ang)) / rb;
      const double e = std::sqrt(u * u + v * v);
      if (e >= 1) return;
      const double ridge = 0.5 + 0.5 * std::cos(2 * kPi * e * ra / pitch);
      const double k = ridge * (1 - e * e) * 0.8;
      rough.at<float>(y, x) = float((1 - k) * rough.at<float>(y, x) + k * 0.8);
      metal.at<float>(y, x) *= float(1 - 0.3 * k);
    });
  }
  // Spot welds: a 5 mm nugget, slightly dished, rough, dark, with a
  // heat-tint ring out to 8 mm.
  for (int i = 0; i < s.spotWelds; ++i) {
    const double cx = rng.uniform() * n, cy = rng.uniform() * n;
    const double rn = 2.5 * mm, rt = 4 * mm;
    around(n, cx, cy, rt, [&](int x, int y, double dx, double dy) {
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r < rn) {
        rough.at<float>(y, x) = 0.7f;
        albedo.at<float>(y, x) = float(0.55 * s.baseAlbedo);
        aniso.at<float>(y, x) = 0;
        height.at<float>(y, x) += float(-0.05 * (1 - (r * r) / (rn * rn)));  // mm dish
      } else {
        const double k = 1 - (r - rn) / (rt - rn);
        albedo.at<float>(y, x) *= float(1 - 0.3 * k);
        rough.at<float>(y, x) += float(0.15 * k);
      }
    });
  }

  SheetTextures out;
  out.baseColor.create(n, n, CV_8UC3);
  out.metallicRoughness.create(n, n, CV_8UC3);
  out.normal.create(n, n, CV_8UC3);
  out.anisotropy.create(n, n, CV_8UC3);
  cv::Mat gx, gy;  // height slopes (mm per mm)
  periodicGradient(height, gx, gy);
  gx /= s.texelMm;
  gy /= s.texelMm;
  auto byte = [](double v) { return std::uint8_t(std::lround(255 * std::clamp(v, 0.0, 1.0))); };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const std::uint8_t b = byte(linearToSrgb(albedo.at<float>(y, x)));
      out.baseColor.at<cv::Vec3b>(y, x) = {b, b, b};
      out.metallicRoughness.at<cv::Vec3b>(y, x) = {0, byte(rough.at<float>(y, x)),
                                                   byte(metal.at<float>(y, x))};
      // Normal of z = h(x, y): (-hx, -hy, 1); image rows run down, +Y up: ny = +hy_down.
      Eigen::Vector3d nm(-gx.at<float>(y, x), gy.at<float>(y, x), 1.0);
      nm.normalize();
      out.normal.at<cv::Vec3b>(y, x) = {byte(0.5 * nm.x() + 0.5), byte(0.5 * nm.y() + 0.5),
                                        byte(0.5 * nm.z() + 0.5)};
      // Across the marks (+Y): the grooves along u spread the normals across them.
      out.anisotropy.at<cv::Vec3b>(y, x) = {128, 255, byte(aniso.at<float>(y, x))};
    }
  return out;
}

std::filesystem::path writeTexturedPartGltf(PartAsset part, const SheetTextures& t,
                                            const SheetTextureSpec& spec,
                                            const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  auto write = [&](const cv::Mat& rgb, const std::string& suffix) {
    const std::string name = part.name + "_" + suffix + ".png";
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 9}))
      throw std::runtime_error("cannot encode " + name);
    writeFileAtomic(dir / name,
                    std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
    return name;
  };
  SheetMaterial& m = part.material;
  m.baseColorImage = write(t.baseColor, "basecolor");
  m.metallicRoughnessImage = write(t.metallicRoughness, "metalrough");
  m.normalImage = write(t.normal, "normal");
  m.anisotropyImage = write(t.anisotropy, "anisotropy");
  m.uvTileM = spec.tileM();
  m.anisotropyStrength = 1.0;
  m.baseColor[0] = m.baseColor[1] = m.baseColor[2] = 1.0;
  m.metallic = m.roughness = 1.0;
  return writePartGltf(part, dir);
}

}  // namespace projmark::assets
