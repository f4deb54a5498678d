#include "renderer/image_output.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {

namespace {

// OIIO encodes into memory and writeFileAtomic (temp name + fsync + rename)
// puts the bytes in place, so images share the one write path of every other
// output: a full disk is the same clear error, and the injected write failure
// of core/atomic_file.h covers images too. Writers without IOProxy support
// (none of the two used here in OIIO 2.4) fall back to a temporary file.
void writeImage(const std::filesystem::path& path, const char* format, const OIIO::ImageSpec& spec,
                const void* pixels) {
  auto out = OIIO::ImageOutput::create(format);
  if (!out) throw std::runtime_error(path.string() + ": no OpenImageIO writer for " + format);
  if (out->supports("ioproxy")) {
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    if (!out->set_ioproxy(&proxy) || !out->open(path.filename().string(), spec) ||
        !out->write_image(spec.format, pixels) || !out->close())
      throw std::runtime_error(path.string() + ": cannot encode image: " + out->geterror());
    writeFileAtomic(path,
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    return;
  }
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::filesystem::path tmp = temporaryPathFor(path);
  if (!out->open(tmp.string(), spec) || !out->write_image(spec.format, pixels) || !out->close()) {
    std::string err = out->geterror();
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": cannot write image: " + err);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

void writeRenderExr(const std::filesystem::path& path, const RenderResult& r) {
  const int w = r.radiance.cols, h = r.radiance.rows;
  const std::vector<std::string> names = {
      "Y",       "projector.Y", "markerId.Y", "projectorPx.X", "projectorPx.Y",
      "depth.Z", "normal.X",    "normal.Y",   "normal.Z"};
  const int nc = int(names.size());
  std::vector<float> px(std::size_t(w) * h * nc);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float* p = &px[(std::size_t(y) * w + x) * nc];
      p[0] = r.radiance.at<float>(y, x);
      p[1] = r.projectorLight.at<float>(y, x);
      p[2] = float(r.markerId.at<int>(y, x));
      cv::Vec2f uv = r.projectorPx.at<cv::Vec2f>(y, x);
      p[3] = uv[0];
      p[4] = uv[1];
      p[5] = r.depth.at<float>(y, x);
      cv::Vec3f n = r.normal.at<cv::Vec3f>(y, x);
      p[6] = n[0];
      p[7] = n[1];
      p[8] = n[2];
    }
  }
  OIIO::ImageSpec spec(w, h, nc, OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.attribute("compression", "zip");
  spec.attribute("projmark:units", "radiance W/(m^2 sr); depth m");
  // OpenImageIO's EXR writer stamps the wall-clock time into "capDate" unless
  // the spec carries a DateTime; an empty one keeps the file a pure function
  // of the render (same scene and seed, same bytes).
  spec.attribute("DateTime", "");
  writeImage(path, "openexr", spec, px.data());
}

RenderResult readRenderExr(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throwInputError(path.string(), "", "cannot open EXR: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
  std::vector<float> px(std::size_t(w) * h * nc);
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, px.data()))
    throwInputError(path.string(), "", "cannot read EXR: " + in->geterror());
  auto channel = [&](const char* name) {
    for (int c = 0; c < nc; ++c)
      if (spec.channelnames[c] == name) return c;
    throwInputError(path.string(), "", std::string("missing channel ") + name);
  };
  int cY = channel("Y"), cP = channel("projector.Y"), cM = channel("markerId.Y"),
      cU = channel("projectorPx.X"), cV = channel("projectorPx.Y"), cZ = channel("depth.Z"),
      cNx = channel("normal.X"), cNy = channel("normal.Y"), cNz = channel("normal.Z");
  RenderResult r;
  r.allocate(w, h);  // every pixel of every image is set below
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float* p = &px[(std::size_t(y) * w + x) * nc];
      r.radiance.at<float>(y, x) = p[cY];
      r.projectorLight.at<float>(y, x) = p[cP];
      r.markerId.at<int>(y, x) = int(std::lround(p[cM]));
      r.projectorPx.at<cv::Vec2f>(y, x) = {p[cU], p[cV]};
      r.depth.at<float>(y, x) = p[cZ];
      r.normal.at<cv::Vec3f>(y, x) = {p[cNx], p[cNy], p[cNz]};
    }
  }
  return r;
}

cv::Mat previewImage(const cv::Mat& radiance, double white) {
  CV_Assert(radiance.type() == CV_32FC1);
  if (!(white > 0)) {
    std::vector<float> v;
    v.reserve(radiance.total());
    for (auto it = radiance.begin<float>(); it != radiance.end<float>(); ++it)
      if (std::isfinite(*it)) v.push_back(*it);
    if (!v.empty()) {
      std::size_t k = std::min(v.size() - 1, std::size_t(0.995 * double(v.size())));
      std::nth_element(v.begin(), v.begin() + k, v.end());
      white = v[k];
    }
    if (!(white > 0)) white = 1.0;
  }
  cv::Mat out(radiance.size(), CV_8UC1);
  for (int y = 0; y < radiance.rows; ++y) {
    for (int x = 0; x < radiance.cols; ++x) {
      double l = std::clamp(double(radiance.at<float>(y, x)) / white, 0.0, 1.0);
      if (!std::isfinite(l)) l = 0;
      double s = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;  // sRGB
      out.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(255.0 * s));
    }
  }
  return out;
}

void writePng(const std::filesystem::path& path, const cv::Mat& image) {
  OIIO::TypeDesc type;
  if (image.depth() == CV_8U)
    type = OIIO::TypeDesc::UINT8;
  else if (image.depth() == CV_16U)
    type = OIIO::TypeDesc::UINT16;
  else
    throw std::invalid_argument("writePng: expected an 8- or 16-bit image");
  cv::Mat img = image.isContinuous() ? image : image.clone();
  if (img.channels() == 3) cv::Mat(img).copyTo(img);  // OpenCV BGR is written as is (grey use)
  OIIO::ImageSpec spec(img.cols, img.rows, img.channels(), type);
  writeImage(path, "png", spec, img.data);
}

}  // namespace projmark
