// Writing renders: one multi-layer OpenEXR file (radiance and AOVs) and PNG
// previews, through OpenImageIO, each written to a temporary name and renamed
// into place (core/atomic_file.h).
//
// EXR channels (all 32-bit float):
//   Y                       radiance, W/(m^2 sr) (shown by any EXR viewer)
//   projector.Y             RenderResult::projectorLight
//   markerId.Y              marker id (exact integers; -1 = none)
//   projectorPx.X, .Y       panel coordinates, NaN where not lit
//   depth.Z                 camera z distance (m), +inf for no hit
//   normal.X, .Y, .Z        world shading normal
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

#include "renderer/render.h"

namespace projmark {

void writeRenderExr(const std::filesystem::path& path, const RenderResult& r);

// Reads the layers of a file written by writeRenderExr back (tests, tools).
RenderResult readRenderExr(const std::filesystem::path& path);

// Tone-mapped 8-bit sRGB preview of a radiance image: `white` radiance maps to
// 1 (default: the 99.5th percentile of the finite values).
cv::Mat previewImage(const cv::Mat& radiance, double white = 0);

// Writes CV_8UC1 / CV_16UC1 / CV_8UC3 as PNG through OpenImageIO, atomically.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace projmark
