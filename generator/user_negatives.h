// The user's own marker-free photographs as negatives (the paper trained on
// photographs of the door): negatives.photos in a dataset spec lists
// folders; every image in them is written to the dataset as an 8-bit grey
// PNG, train/neg/user/uNNNNNN.png, and listed in bg.txt after the crops and
// the full frames, so the trainer mines windows from them at every position
// and scale. Off unless a spec asks for it; nothing of projmark's own
// benchmarks or defaults points at any photograph.
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

namespace projmark {

// The image files (png, jpg, jpeg, tif, tiff, bmp; any case) directly in
// each folder, folder by folder, sorted by name. Throws InputError naming
// the folder when it is missing or holds no image.
std::vector<std::filesystem::path> listUserPhotos(const std::vector<std::filesystem::path>& dirs);

// The plan's list: [{"source": absolute path, "file": "train/neg/user/uNNNNNN.png"}].
nlohmann::json userNegativesPlan(const std::vector<std::filesystem::path>& photos);

// Writes every listed photo into the dataset directory `dir` (atomically;
// the same photo gives the same bytes, so a resumed or sharded run rewrites
// identical files). Throws InputError naming the photo when it cannot be
// read or is larger than the image_pixels limit.
void importUserNegatives(const nlohmann::json& list, const std::filesystem::path& dir);

}  // namespace projmark
