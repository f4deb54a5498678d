#include "assets/tools/gltf_writer.h"

#include "assets/tools/gltf_model.h"

#include <cstring>
#include <stdexcept>

#include <tiny_gltf.h>

#include "core/atomic_file.h"

namespace projmark::assets {

int addBufferView(tinygltf::Model& model, const void* data, std::size_t bytes, int target) {
  auto& buf = model.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

int addVec3Accessor(tinygltf::Model& model, const std::vector<Eigen::Vector3f>& v, bool bounds) {
  std::vector<float> flat;
  flat.reserve(v.size() * 3);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& p : v) {
    flat.insert(flat.end(), {p.x(), p.y(), p.z()});
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  tinygltf::Accessor a;
  a.bufferView =
      addBufferView(model, flat.data(), flat.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC3;
  a.count = v.size();
  if (bounds) {
    a.minValues = {lo.x(), lo.y(), lo.z()};
    a.maxValues = {hi.x(), hi.y(), hi.z()};
  }
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size() - 1);
}

int addVec2Accessor(tinygltf::Model& model, const std::vector<Eigen::Vector2f>& v) {
  std::vector<float> flat;
  flat.reserve(v.size() * 2);
  for (const auto& p : v) flat.insert(flat.end(), {p.x(), p.y()});
  tinygltf::Accessor a;
  a.bufferView =
      addBufferView(model, flat.data(), flat.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = TINYGLTF_TYPE_VEC2;
  a.count = v.size();
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size() - 1);
}

int addIndexAccessor(tinygltf::Model& model, const std::vector<std::uint32_t>& indices) {
  tinygltf::Accessor idx;
  idx.bufferView = addBufferView(model, indices.data(), indices.size() * 4,
                                 TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  idx.type = TINYGLTF_TYPE_SCALAR;
  idx.count = indices.size();
  model.accessors.push_back(idx);
  return static_cast<int>(model.accessors.size() - 1);
}

std::filesystem::path writeModelAtomic(tinygltf::Model& model, const std::filesystem::path& dir,
                                       const std::string& name) {
  // tinygltf writes the .bin beside the .gltf; write both into a scratch
  // directory, then move them into place atomically.
  std::filesystem::path scratch = temporaryPathFor(dir / (name + ".scratch"));
  std::filesystem::create_directories(scratch);
  std::filesystem::path tmpGltf = scratch / (name + ".gltf");
  tinygltf::TinyGLTF writer;
  bool ok = writer.WriteGltfSceneToFile(&model, tmpGltf.string(), false, false, true, false);
  if (!ok) {
    std::filesystem::remove_all(scratch);
    throw std::runtime_error("cannot write " + tmpGltf.string());
  }
  std::string gltfText = readFile(tmpGltf);
  std::string binBytes = readFile(scratch / (name + ".bin"));
  std::filesystem::remove_all(scratch);
  writeFileAtomic(dir / (name + ".bin"), binBytes);
  writeFileAtomic(dir / (name + ".gltf"), gltfText);
  return dir / (name + ".gltf");
}

namespace {

// A texture of image file `uri` (repeat, trilinear): its index; -1 for none.
int addTexture(tinygltf::Model& model, const std::string& uri) {
  if (uri.empty()) return -1;
  if (model.samplers.empty()) {
    tinygltf::Sampler s;
    s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_REPEAT;
    model.samplers.push_back(s);
  }
  tinygltf::Image img;
  img.uri = uri;
  img.mimeType = "image/png";
  model.images.push_back(img);
  tinygltf::Texture t;
  t.sampler = 0;
  t.source = static_cast<int>(model.images.size() - 1);
  model.textures.push_back(t);
  return static_cast<int>(model.textures.size() - 1);
}

}  // namespace

std::filesystem::path writePartGltf(const PartAsset& part, const std::filesystem::path& dir) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "projmark make_assets";
  model.buffers.resize(1);
  model.buffers[0].uri = part.name + ".bin";

  tinygltf::Material mat;
  mat.name = "untreated_sheet_metal";
  mat.pbrMetallicRoughness.baseColorFactor = {
      part.material.baseColor[0], part.material.baseColor[1], part.material.baseColor[2], 1.0};
  mat.pbrMetallicRoughness.metallicFactor = part.material.metallic;
  mat.pbrMetallicRoughness.roughnessFactor = part.material.roughness;
  mat.doubleSided = false;
  const SheetMaterial& sm = part.material;
  mat.pbrMetallicRoughness.baseColorTexture.index = addTexture(model, sm.baseColorImage);
  mat.pbrMetallicRoughness.metallicRoughnessTexture.index =
      addTexture(model, sm.metallicRoughnessImage);
  mat.normalTexture.index = addTexture(model, sm.normalImage);
  if (const int a = addTexture(model, sm.anisotropyImage); a >= 0 || sm.anisotropyStrength > 0) {
    tinygltf::Value::Object ext;
    ext["anisotropyStrength"] = tinygltf::Value(sm.anisotropyStrength);
    if (a >= 0) {
      tinygltf::Value::Object tex;
      tex["index"] = tinygltf::Value(a);
      ext["anisotropyTexture"] = tinygltf::Value(tex);
    }
    mat.extensions["KHR_materials_anisotropy"] = tinygltf::Value(ext);
    model.extensionsUsed.push_back("KHR_materials_anisotropy");
  }
  model.materials.push_back(mat);

  tinygltf::Scene scene;
  scene.name = part.name;
  for (const auto& nm : part.meshes) {
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = 0;
    prim.attributes["POSITION"] = addVec3Accessor(model, nm.mesh.positions, true);
    prim.attributes["NORMAL"] = addVec3Accessor(model, nm.mesh.normals, false);
    if (sm.uvTileM > 0) {
      std::vector<Eigen::Vector2f> uvs;
      uvs.reserve(nm.mesh.positions.size());
      for (const auto& p : nm.mesh.positions)
        uvs.emplace_back(float(p.x() / sm.uvTileM), float(-p.y() / sm.uvTileM));
      prim.attributes["TEXCOORD_0"] = addVec2Accessor(model, uvs);
    }
    prim.indices = addIndexAccessor(model, nm.mesh.indices);

    tinygltf::Mesh mesh;
    mesh.name = nm.name;
    mesh.primitives.push_back(prim);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = nm.name;
    node.mesh = static_cast<int>(model.meshes.size() - 1);
    model.nodes.push_back(node);
    scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  return writeModelAtomic(model, dir, part.name);
}

}  // namespace projmark::assets
