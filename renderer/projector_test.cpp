// The projector's irradiance on a Lambertian plane against the closed form
// E = P t f^2 cos(theta_x) / (W H cos^3(theta_a) r^2) (renderer/projector.h):
// inverse-square and cosine law with the panel value, contrast and power.
#include "renderer/projector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/math.h"
#include "renderer/projection.h"
#include "renderer/render.h"
#include "renderer/test_scenes.h"

namespace projmark {
namespace {

using testing::lookAtTransform;
using testing::meshPart;
using testing::pinholeCamera;
using testing::uniformProjector;

struct Case {
  double distance;        // projector to plane centre, m
  double tiltDeg;         // plane rotation about Y
  Eigen::Vector2d panel;  // panel point the camera looks at
  double aperture;        // projector lens radius, m
};

double meanCentre(const cv::Mat& m, int half) {
  double s = 0;
  int n = 0;
  for (int y = m.rows / 2 - half; y < m.rows / 2 + half; ++y)
    for (int x = m.cols / 2 - half; x < m.cols / 2 + half; ++x, ++n) s += m.at<float>(y, x);
  return s / n;
}

TEST(ProjectorIrradiance, InverseSquareAndCosineLawWithinOnePercent) {
  const double albedo = 0.8, value = 0.7, contrast = 1000, power = 2.0;
  const std::vector<Case> cases = {
      {0.5, 0, {960, 600}, 0},  {1.0, 0, {960, 600}, 0},     {2.0, 0, {960, 600}, 0},
      {1.0, 30, {960, 600}, 0}, {1.0, 60, {960, 600}, 0},    {0.7, 45, {1500, 250}, 0},
      {1.0, 0, {300, 1000}, 0}, {1.0, 0, {960, 600}, 0.005}, {1.5, 20, {1200, 700}, 0.01},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("distance " + std::to_string(c.distance) + " tilt " + std::to_string(c.tiltDeg) +
                 " panel (" + std::to_string(c.panel.x()) + ", " + std::to_string(c.panel.y()) +
                 ") aperture " + std::to_string(c.aperture));
    Scene s;
    Transform plane = Transform::Identity();
    plane.linear() =
        Eigen::AngleAxisd(c.tiltDeg * kPi / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    s.parts.push_back(meshPart(makeRectangleMesh(8, 8), plane, LambertianMaterial{albedo}));
    Eigen::Vector3d pos(0, 0, c.distance);
    ProjectorModel proj =
        uniformProjector(lookAtTransform(pos, Eigen::Vector3d::Zero()), value, 1.0, c.aperture);
    proj.contrastRatio = contrast;
    proj.powerW = power;
    proj.focusDistanceM = c.distance;
    // The plane point seen through panel point c.panel.
    Ray ray = panelRay(proj, c.panel);
    Eigen::Vector3d n = plane.linear().col(2);
    double t = (plane.translation() - ray.origin).dot(n) / ray.direction.dot(n);
    Eigen::Vector3d q = ray.origin + t * ray.direction;
    s.projectors.push_back(proj);
    s.camera = pinholeCamera(pos, q, 16, 16, 0.2);

    RenderSettings rs;
    rs.spp = 16;
    rs.maxDepth = 1;
    RenderResult r = render(s, rs);

    double tr = 1.0 / contrast + (1.0 - 1.0 / contrast) * value;
    double f = proj.focalPx();
    Eigen::Vector3d toLens = pos - q;
    double dist = toLens.norm();
    double cosX = n.dot(toLens) / dist;
    double cosA = proj.worldFromProjector.linear().col(2).dot(-toLens) / dist;
    double e = power * tr * f * f / (1920.0 * 1200.0) * cosX / (std::pow(cosA, 3) * dist * dist);
    double expected = albedo / kPi * e;
    double got = meanCentre(r.radiance, 4);
    EXPECT_NEAR(got / expected, 1.0, 0.01) << "expected " << expected << " got " << got;
    // All of it came from the projector.
    EXPECT_NEAR(meanCentre(r.projectorLight, 4) / got, 1.0, 1e-6);
  }
}

TEST(ProjectorIrradiance, FullWhitePanelEmitsItsPower) {
  // Integrate E over a large plane facing the projector: the flux that lands
  // is the projector power (the panel's whole frustum hits the plane).
  ProjectorModel p = uniformProjector(Transform::Identity(), 1.0, 1.0, 0.0);
  p.contrastRatio = 1e9;
  p.powerW = 3.0;
  p.horizontalFovDeg = 50;
  p.panelWidth = 64;
  p.panelHeight = 40;
  p.clearPanel();
  p.panel.setTo(1.0);
  ProjectorLight light(p);
  // Plane z = 1, sampled on a fine grid over the panel's footprint.
  double f = p.focalPx();
  double xMax = 0.5 * p.panelWidth / f, yMax = 0.5 * p.panelHeight / f;
  int n = 2000;
  double flux = 0, dx = 2 * xMax / n, dy = 2 * yMax / n;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d x(-xMax + (i + 0.5) * dx, -yMax + (j + 0.5) * dy, 1.0);
      auto e = light.emission(Eigen::Vector3d::Zero(), x);
      double r2 = x.squaredNorm(), cosX = 1.0 / std::sqrt(r2);
      flux += e.intensity * cosX / r2 * dx * dy;
    }
  }
  EXPECT_NEAR(flux / p.powerW, 1.0, 0.005);
}

TEST(ProjectorIrradiance, GridBetweenPixelsIsDarkAndBlackLevelFollowsContrast) {
  ProjectorModel p = uniformProjector(Transform::Identity(), 0.0, 0.64, 0.0);
  p.contrastRatio = 500;
  ProjectorLight light(p);
  // Lit square of side 0.8 px centred in each pixel.
  EXPECT_NEAR(light.panelTransmission({10.5, 20.5}), (1.0 / 500) / 0.64, 1e-12);
  EXPECT_NEAR(light.panelTransmission({10.89, 20.5}), (1.0 / 500) / 0.64, 1e-12);
  EXPECT_EQ(light.panelTransmission({10.95, 20.5}), 0.0);
  EXPECT_EQ(light.panelTransmission({10.5, 20.05}), 0.0);
  EXPECT_EQ(light.panelTransmission({-0.5, 20.5}), 0.0);
  EXPECT_EQ(light.panelTransmission({1920.5, 20.5}), 0.0);
  // Averaged over a pixel the grid only redistributes light: the mean
  // transmission is the panel value's t, whatever the fill factor.
  int n = 1000;
  double sum = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      sum += light.panelTransmission({7 + (i + 0.5) / n, 3 + (j + 0.5) / n});
  EXPECT_NEAR(sum / (double(n) * n), 1.0 / 500, 1e-5);
}

}  // namespace
}  // namespace projmark
