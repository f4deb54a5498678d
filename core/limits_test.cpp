#include "core/limits.h"

#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/error.h"

namespace projmark {
namespace {

std::string limitMessage(Limit limit, double value, std::string_view file, std::string_view path,
                         std::string_view what = {}) {
  try {
    checkLimit(limit, value, file, path, what);
  } catch (const LimitError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Limits, TableIsInEnumOrderWithPrefixedVariables) {
  std::size_t n = 0;
  const LimitInfo* table = limitTable(&n);
  ASSERT_EQ(n, 10u);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(static_cast<std::size_t>(table[i].limit), i) << table[i].name;
    EXPECT_EQ(table[i].envVar.substr(0, 13), "PROJMARK_MAX_") << table[i].name;
    EXPECT_GT(table[i].defaultValue, 0) << table[i].name;
  }
}

TEST(Limits, AtTheLimitPassesAboveThrowsWithTheExactMessage) {
  EXPECT_NO_THROW(checkLimit(Limit::ImagePixels, 1e8, "a.json", "/camera/resolution"));
  EXPECT_EQ(limitMessage(Limit::ImagePixels, 1e12, "a.json", "/camera/resolution",
                         "camera width x height"),
            "a.json: /camera/resolution: 1000000000000 px exceeds the image_pixels limit of "
            "100000000 px (camera width x height); raise it with the environment variable "
            "PROJMARK_MAX_IMAGE_PIXELS=N");
  EXPECT_EQ(limitMessage(Limit::SamplesPerPixel, 1e9, "", "--spp"),
            "--spp: 1000000000 samples exceeds the samples_per_pixel limit of 65536 samples "
            "(samples per pixel of one render); raise it with the environment variable "
            "PROJMARK_MAX_SAMPLES_PER_PIXEL=N");
  EXPECT_EQ(limitMessage(Limit::MeshTriangles, 1e9, "part.gltf", "/meshes/0/primitives/0"),
            "part.gltf: /meshes/0/primitives/0: 1000000000 triangles exceeds the mesh_triangles "
            "limit of 50000000 triangles (triangles of one mesh file); raise it with the "
            "environment variable PROJMARK_MAX_MESH_TRIANGLES=N");
}

TEST(Limits, NanIsRefused) {
  EXPECT_THROW(checkLimit(Limit::DatasetItems, std::nan(""), "", ""), LimitError);
}

TEST(Limits, LimitErrorIsAnInputError) {
  // app/projmark.cpp maps InputError to exit code 2; LimitError must follow.
  EXPECT_THROW(checkLimit(Limit::VecSamples, 1e12, "", ""), InputError);
}

TEST(Limits, OverrideRaisesAndRestores) {
  setLimitOverride(Limit::WindowSide, 1000);
  EXPECT_NO_THROW(checkLimit(Limit::WindowSide, 999, "", ""));
  setLimitOverride(Limit::WindowSide, -1);
  EXPECT_THROW(checkLimit(Limit::WindowSide, 999, "", ""), LimitError);
}

TEST(Limits, EnvironmentRaisesAndMalformedValuesAreNamed) {
  // Each limit reads its variable once, so this test uses one no other test checks first.
  ::setenv("PROJMARK_MAX_MESH_VERTICES", "12x", 1);
  try {
    limitValue(Limit::MeshVertices);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "environment variable PROJMARK_MAX_MESH_VERTICES='12x': expected a positive "
                 "integer (the mesh_vertices limit in vertices)");
  }
  ::setenv("PROJMARK_MAX_MESH_VERTICES", "70000000", 1);
  EXPECT_EQ(limitValue(Limit::MeshVertices), 70'000'000);
  EXPECT_NO_THROW(checkLimit(Limit::MeshVertices, 6e7, "", ""));
  ::unsetenv("PROJMARK_MAX_MESH_VERTICES");
}

std::string insideMessage(const std::filesystem::path& rel) {
  try {
    resolveInside("/data/out", rel, "spec.json", "/output/images");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ResolveInside, KeepsRelativePathsInside) {
  EXPECT_EQ(resolveInside("/data/out", "images/a.png"), "/data/out/images/a.png");
  EXPECT_EQ(resolveInside("/data/out", "./images/../labels/x.json"), "/data/out/labels/x.json");
  EXPECT_EQ(resolveInside("out", "a/b/../c"), "out/a/c");
}

TEST(ResolveInside, RejectsEscapesWithTheExactMessages) {
  EXPECT_EQ(insideMessage("/etc/passwd"),
            "spec.json: /output/images: \"/etc/passwd\" is an absolute path; expected a path "
            "relative to the output directory /data/out");
  EXPECT_EQ(insideMessage("../elsewhere"),
            "spec.json: /output/images: \"../elsewhere\" leaves the output directory /data/out "
            "(\"..\" is not allowed to climb above it)");
  EXPECT_EQ(insideMessage("a/../../b"),
            "spec.json: /output/images: \"a/../../b\" leaves the output directory /data/out "
            "(\"..\" is not allowed to climb above it)");
  EXPECT_EQ(insideMessage(""),
            "spec.json: /output/images: expected a path relative to the output directory, got "
            "\"\"");
  EXPECT_EQ(insideMessage("a/.."),
            "spec.json: /output/images: \"a/..\" names the output directory itself; expected a "
            "file or folder in it");
}

}  // namespace
}  // namespace projmark
