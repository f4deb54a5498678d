// Brown–Conrady lens distortion, exactly as OpenCV's cv::projectPoints applies
// it with distCoeffs = (k1, k2, p1, p2, k3):
//
//   r2 = x^2 + y^2
//   x' = x (1 + k1 r2 + k2 r2^2 + k3 r2^3) + 2 p1 x y + p2 (r2 + 2 x^2)
//   y' = y (1 + k1 r2 + k2 r2^2 + k3 r2^3) + p1 (r2 + 2 y^2) + 2 p2 x y
//
// on normalized image coordinates (x, y) = (X/Z, Y/Z) in the camera frame
// (OpenCV convention: +x right, +y down, +z forward). Pixel coordinates are
// then u = fx x' + cx, v = fy y' + cy.
//
// | name | type   | unit | default | meaning                         |
// |------|--------|------|---------|---------------------------------|
// | k1   | double | -    | 0       | radial coefficient of r^2       |
// | k2   | double | -    | 0       | radial coefficient of r^4       |
// | k3   | double | -    | 0       | radial coefficient of r^6       |
// | p1   | double | -    | 0       | tangential (decentering) coeff. |
// | p2   | double | -    | 0       | tangential (decentering) coeff. |
#pragma once

#include <array>

#include <Eigen/Core>

namespace projmark {

class JsonReader;

struct BrownConrady {
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;

  bool isIdentity() const { return k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0; }
  // In OpenCV's distCoeffs order (k1, k2, p1, p2, k3).
  std::array<double, 5> openCvCoefficients() const { return {k1, k2, p1, p2, k3}; }

  // {"k1": .., "k2": .., "k3": .., "p1": .., "p2": ..}, each optional
  // (default 0); unknown fields are rejected.
  static BrownConrady fromJson(const JsonReader& r);
};

// Ideal normalized -> distorted normalized coordinates (the forward model).
Eigen::Vector2d distortNormalized(const Eigen::Vector2d& xy, const BrownConrady& k);

// Distorted normalized -> ideal normalized: Newton iteration on the forward
// model (with the Jacobian below), converging to < 1e-10 in the field of view
// of any physically plausible lens. Throws std::runtime_error if it does not
// converge (the model is not invertible there, e.g. far outside the image).
Eigen::Vector2d undistortNormalized(const Eigen::Vector2d& xyDistorted, const BrownConrady& k);

// d(distorted)/d(ideal) at xy: used by the Newton inverse and by the camera
// to map pixel footprints.
Eigen::Matrix2d distortJacobian(const Eigen::Vector2d& xy, const BrownConrady& k);

}  // namespace projmark
