// The pieces of a glTF 2.0 model the asset tools build with tinygltf: one
// buffer, float32 attribute accessors, uint32 indices, and the atomic write
// of NAME.gltf + NAME.bin (assets/tools/gltf_writer.cpp defines them; the
// part writer and the cell pieces' writer share them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tinygltf {
class Model;
}

namespace projmark::assets {

// Appends raw bytes to buffer 0 (4-byte aligned); returns the view's index.
int addBufferView(tinygltf::Model& model, const void* data, std::size_t bytes, int target);
// A VEC3 float accessor (with min / max when `bounds`, as POSITION needs).
int addVec3Accessor(tinygltf::Model& model, const std::vector<Eigen::Vector3f>& v, bool bounds);
int addVec2Accessor(tinygltf::Model& model, const std::vector<Eigen::Vector2f>& v);
// A uint32 SCALAR accessor of triangle indices.
int addIndexAccessor(tinygltf::Model& model, const std::vector<std::uint32_t>& indices);
// Writes DIR/NAME.gltf and DIR/NAME.bin (the model's buffer 0 must have the
// uri NAME.bin), both atomically; returns the .gltf path.
std::filesystem::path writeModelAtomic(tinygltf::Model& model, const std::filesystem::path& dir,
                                       const std::string& name);

}  // namespace projmark::assets
