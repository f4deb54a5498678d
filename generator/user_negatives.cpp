#include "generator/user_negatives.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/limits.h"
#include "generator/dataset_writer.h"

namespace projmark {

namespace fs = std::filesystem;

namespace {

bool isImage(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
         ext == ".bmp";
}

}  // namespace

std::vector<fs::path> listUserPhotos(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> out;
  for (const fs::path& d : dirs) {
    std::error_code ec;
    if (!fs::is_directory(d, ec))
      throw InputError(d.string() + ": negatives.photos: expected a folder of photographs");
    std::vector<fs::path> here;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.is_regular_file() && isImage(e.path())) here.push_back(fs::absolute(e.path()));
    if (here.empty())
      throw InputError(d.string() +
                       ": negatives.photos: expected image files (png, jpg, tif, bmp), found none");
    std::sort(here.begin(), here.end());
    out.insert(out.end(), here.begin(), here.end());
  }
  return out;
}

nlohmann::json userNegativesPlan(const std::vector<fs::path>& photos) {
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < photos.size(); ++i) {
    char name[48];  // 16 + up to 20 digits + 4 + NUL
    std::snprintf(name, sizeof name, "train/neg/user/u%06zu.png", i);
    list.push_back({{"source", photos[i].string()}, {"file", name}});
  }
  return list;
}

void importUserNegatives(const nlohmann::json& list, const fs::path& dir) {
  for (const auto& e : list) {
    const std::string source = e.at("source").get<std::string>();
    cv::Mat img;
    try {
      img = cv::imread(source, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      img = cv::Mat();
    }
    if (img.empty())
      throw InputError(source +
                       ": negatives.photos: cannot read this image (expected png, jpg, "
                       "tif or bmp)");
    checkLimit(Limit::ImagePixels, double(img.cols) * img.rows, source, "negatives.photos");
    writePngAtomic(dir / e.at("file").get<std::string>(), img);
  }
}

}  // namespace projmark
