#include "renderer/mesh.h"

#include <cmath>
#include <cstring>
#include <functional>

#include "core/error.h"
#include "core/limits.h"
#include "core/math.h"

// tinygltf's implementation is compiled once for the whole program, in
// assets/tools/tinygltf_impl.cpp (projmark_assets, which also sets the
// TINYGLTF_NO_STB_IMAGE* definitions: geometry needs no textures).
#include <tiny_gltf.h>

namespace projmark {

namespace {

bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

Eigen::Matrix4d nodeMatrix(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[c * 4 + r];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3)
    t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)  // glTF quaternions are (x, y, z, w)
    t.rotate(
        Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]));
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

// Reads element `i` of a float VEC3 accessor.
class Vec3Reader {
 public:
  Vec3Reader(const tinygltf::Model& model, int accessorIndex, const std::string& file,
             const char* what) {
    if (accessorIndex < 0 || accessorIndex >= int(model.accessors.size()))
      throwInputError(file, "", std::string("bad accessor for ") + what);
    const auto& acc = model.accessors[accessorIndex];
    if (acc.type != TINYGLTF_TYPE_VEC3 || acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      throwInputError(file, "", std::string(what) + ": expected a float VEC3 accessor");
    const auto& view = model.bufferViews.at(acc.bufferView);
    const auto& buffer = model.buffers.at(view.buffer);
    // Before the size check below, whose arithmetic a huge count would overflow.
    checkLimit(Limit::MeshVertices, static_cast<double>(acc.count), file, "",
               std::string(what) + " accessor count");
    count_ = acc.count;
    stride_ = view.byteStride ? view.byteStride : 12;
    data_ = buffer.data.data() + view.byteOffset + acc.byteOffset;
    if (view.byteOffset + acc.byteOffset + (count_ ? (count_ - 1) * stride_ + 12 : 0) >
        buffer.data.size())
      throwInputError(file, "", std::string(what) + ": accessor runs past its buffer");
  }
  std::size_t size() const { return count_; }
  Eigen::Vector3f operator[](std::size_t i) const {
    float v[3];
    std::memcpy(v, data_ + i * stride_, sizeof v);
    return {v[0], v[1], v[2]};
  }

 private:
  const unsigned char* data_ = nullptr;
  std::size_t count_ = 0, stride_ = 12;
};

// Element `i` of a float VECn accessor (TEXCOORD_0, TANGENT).
template <int N>
std::vector<Eigen::Matrix<float, N, 1>> readFloats(const tinygltf::Model& model, int accessorIndex,
                                                   const std::string& file, const char* what) {
  if (accessorIndex < 0 || accessorIndex >= int(model.accessors.size()))
    throwInputError(file, "", std::string("bad accessor for ") + what);
  const auto& acc = model.accessors[accessorIndex];
  const int type = N == 2 ? TINYGLTF_TYPE_VEC2 : N == 3 ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_VEC4;
  if (acc.type != type || acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
    throwInputError(file, "",
                    std::string(what) + ": expected a float VEC" + std::to_string(N) + " accessor");
  const auto& view = model.bufferViews.at(acc.bufferView);
  const auto& buffer = model.buffers.at(view.buffer);
  checkLimit(Limit::MeshVertices, static_cast<double>(acc.count), file, "",
             std::string(what) + " accessor count");
  const std::size_t size = N * sizeof(float), stride = view.byteStride ? view.byteStride : size;
  if (view.byteOffset + acc.byteOffset + (acc.count ? (acc.count - 1) * stride + size : 0) >
      buffer.data.size())
    throwInputError(file, "", std::string(what) + ": accessor runs past its buffer");
  const unsigned char* p = buffer.data.data() + view.byteOffset + acc.byteOffset;
  std::vector<Eigen::Matrix<float, N, 1>> out(acc.count);
  for (std::size_t i = 0; i < acc.count; ++i) std::memcpy(out[i].data(), p + i * stride, size);
  return out;
}

std::vector<std::uint32_t> readIndices(const tinygltf::Model& model, int accessorIndex,
                                       const std::string& file) {
  const auto& acc = model.accessors.at(accessorIndex);
  const auto& view = model.bufferViews.at(acc.bufferView);
  const auto& buffer = model.buffers.at(view.buffer);
  std::size_t size = tinygltf::GetComponentSizeInBytes(acc.componentType);
  if (acc.type != TINYGLTF_TYPE_SCALAR || (size != 1 && size != 2 && size != 4))
    throwInputError(file, "", "indices: expected an unsigned scalar accessor");
  std::size_t stride = view.byteStride ? view.byteStride : size;
  const unsigned char* p = buffer.data.data() + view.byteOffset + acc.byteOffset;
  if (view.byteOffset + acc.byteOffset + (acc.count ? (acc.count - 1) * stride + size : 0) >
      buffer.data.size())
    throwInputError(file, "", "indices: accessor runs past its buffer");
  checkLimit(Limit::MeshTriangles, static_cast<double>(acc.count) / 3, file, "",
             "triangles of one index accessor");
  if (view.byteOffset + acc.byteOffset > buffer.data.size())
    throwInputError(file, "", "indices: accessor starts past its buffer");
  std::vector<std::uint32_t> out(acc.count);
  for (std::size_t i = 0; i < acc.count; ++i) {
    const unsigned char* e = p + i * stride;
    if (size == 1) {
      out[i] = *e;
    } else if (size == 2) {
      std::uint16_t v;
      std::memcpy(&v, e, 2);
      out[i] = v;
    } else {
      std::memcpy(&out[i], e, 4);
    }
  }
  return out;
}

void computeNormals(TriangleMesh& m, std::size_t firstVertex, std::size_t firstIndex) {
  for (std::size_t v = firstVertex; v < m.positions.size(); ++v)
    m.normals[v] = Eigen::Vector3f::Zero();
  for (std::size_t i = firstIndex; i + 2 < m.indices.size(); i += 3) {
    const auto& a = m.positions[m.indices[i]];
    const auto& b = m.positions[m.indices[i + 1]];
    const auto& c = m.positions[m.indices[i + 2]];
    Eigen::Vector3f n = (b - a).cross(c - a);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) m.normals[m.indices[i + k]] += n;
  }
  for (std::size_t v = firstVertex; v < m.positions.size(); ++v) {
    float len = m.normals[v].norm();
    m.normals[v] = len > 0 ? Eigen::Vector3f(m.normals[v] / len) : Eigen::Vector3f::UnitZ();
  }
}

// Tangents along +u from the UVs of the triangles from firstIndex on
// (Lengyel 2001), area-weighted, orthogonalised against the normals; w such
// that the bitangent w n x t points along -v, up the image (glTF's normal
// maps have +Y up and v = 0 at the image's top).
void computeTangents(TriangleMesh& m, std::size_t firstVertex, std::size_t firstIndex) {
  const std::size_t n = m.positions.size();
  std::vector<Eigen::Vector3f> tu(n - firstVertex, Eigen::Vector3f::Zero()), tv = tu;
  for (std::size_t i = firstIndex; i + 2 < m.indices.size(); i += 3) {
    const std::uint32_t a = m.indices[i], b = m.indices[i + 1], c = m.indices[i + 2];
    const Eigen::Vector3f e1 = m.positions[b] - m.positions[a],
                          e2 = m.positions[c] - m.positions[a];
    const Eigen::Vector2f d1 = m.uvs[b] - m.uvs[a], d2 = m.uvs[c] - m.uvs[a];
    const float det = d1.x() * d2.y() - d2.x() * d1.y();
    if (det == 0) continue;  // degenerate UVs: no direction
    // Scaled by det (not divided): each triangle's weight is its area.
    const float s = std::copysign(1.0f, det) * e1.cross(e2).norm() / std::abs(det);
    const Eigen::Vector3f du = (e1 * d2.y() - e2 * d1.y()) * s;
    const Eigen::Vector3f dv = (e2 * d1.x() - e1 * d2.x()) * s;
    for (std::uint32_t v : {a, b, c}) {
      tu[v - firstVertex] += du;
      tv[v - firstVertex] += dv;
    }
  }
  for (std::size_t v = firstVertex; v < n; ++v) {
    const Eigen::Vector3f& nv = m.normals[v];
    Eigen::Vector3f t = tu[v - firstVertex] - nv * nv.dot(tu[v - firstVertex]);
    if (!(t.squaredNorm() > 0)) {
      // Any direction in the tangent plane.
      t = std::abs(nv.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
      t -= nv * nv.dot(t);
    }
    t.normalize();
    const float w = nv.cross(t).dot(tv[v - firstVertex]) > 0 ? -1.0f : 1.0f;
    m.tangents[v] = {t.x(), t.y(), t.z(), w};
  }
}

}  // namespace

Eigen::AlignedBox3f TriangleMesh::bounds() const {
  Eigen::AlignedBox3f b;
  for (const auto& p : positions) b.extend(p);
  return b;
}

TriangleMesh loadGltfMesh(const std::filesystem::path& file) try {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const std::string name = file.string();
  if (!std::filesystem::exists(file)) throwInputError(name, "", "glTF file does not exist");
  bool ok = file.extension() == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, name)
                                       : loader.LoadASCIIFromFile(&model, &err, &warn, name);
  if (!ok) throwInputError(name, "", "cannot load glTF: " + err);

  TriangleMesh mesh;
  std::vector<bool> onPath(model.nodes.size(), false);
  std::function<void(int, const Eigen::Matrix4d&)> visit = [&](int nodeIndex,
                                                               const Eigen::Matrix4d& parent) {
    if (nodeIndex < 0 || nodeIndex >= int(model.nodes.size()))
      throwInputError(name, "", "bad node index " + std::to_string(nodeIndex));
    // A node that is its own ancestor would recurse forever (found by fuzz/fuzz_gltf).
    if (onPath[nodeIndex])
      throwInputError(name, "", "node " + std::to_string(nodeIndex) + " is its own ancestor");
    onPath[nodeIndex] = true;
    const auto& node = model.nodes[nodeIndex];
    Eigen::Matrix4d world = parent * nodeMatrix(node);
    if (node.mesh >= 0) {
      Eigen::Matrix3d normalMatrix = world.topLeftCorner<3, 3>().inverse().transpose();
      bool flip = world.topLeftCorner<3, 3>().determinant() < 0;
      for (const auto& prim : model.meshes.at(node.mesh).primitives) {
        int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES) continue;  // points and lines have no area
        auto pos = prim.attributes.find("POSITION");
        if (pos == prim.attributes.end()) throwInputError(name, "", "primitive without POSITION");
        Vec3Reader positions(model, pos->second, name, "POSITION");
        std::size_t base = mesh.positions.size(), firstIndex = mesh.indices.size();
        for (std::size_t i = 0; i < positions.size(); ++i) {
          Eigen::Vector4d p(positions[i].x(), positions[i].y(), positions[i].z(), 1.0);
          mesh.positions.push_back((world * p).head<3>().cast<float>());
        }
        mesh.normals.resize(mesh.positions.size(), Eigen::Vector3f::UnitZ());
        std::vector<std::uint32_t> idx;
        if (prim.indices >= 0) {
          idx = readIndices(model, prim.indices, name);
        } else {
          idx.resize(positions.size());
          for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
        }
        if (idx.size() % 3) throwInputError(name, "", "triangle index count not a multiple of 3");
        for (std::size_t i = 0; i < idx.size(); i += 3) {
          for (int k = 0; k < 3; ++k) {
            std::uint32_t v = idx[i + (flip ? 2 - k : k)];
            if (v >= positions.size()) throwInputError(name, "", "vertex index out of range");
            mesh.indices.push_back(static_cast<std::uint32_t>(base + v));
          }
        }
        auto nrm = prim.attributes.find("NORMAL");
        if (nrm != prim.attributes.end()) {
          Vec3Reader normals(model, nrm->second, name, "NORMAL");
          if (normals.size() != positions.size())
            throwInputError(name, "", "NORMAL and POSITION counts differ");
          for (std::size_t i = 0; i < normals.size(); ++i) {
            Eigen::Vector3d n = normalMatrix * normals[i].cast<double>();
            double len = n.norm();
            mesh.normals[base + i] =
                len > 0 ? Eigen::Vector3f((n / len).cast<float>()) : Eigen::Vector3f::UnitZ();
          }
        } else {
          computeNormals(mesh, base, firstIndex);
        }
        auto uv = prim.attributes.find("TEXCOORD_0");
        if (uv != prim.attributes.end()) {
          const auto uvs = readFloats<2>(model, uv->second, name, "TEXCOORD_0");
          if (uvs.size() != positions.size())
            throwInputError(name, "", "TEXCOORD_0 and POSITION counts differ");
          mesh.uvs.resize(base, Eigen::Vector2f::Zero());
          mesh.uvs.insert(mesh.uvs.end(), uvs.begin(), uvs.end());
          mesh.tangents.resize(mesh.positions.size(), Eigen::Vector4f(1, 0, 0, 1));
          auto tan = prim.attributes.find("TANGENT");
          if (tan != prim.attributes.end()) {
            const auto t = readFloats<4>(model, tan->second, name, "TANGENT");
            if (t.size() != positions.size())
              throwInputError(name, "", "TANGENT and POSITION counts differ");
            const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
            for (std::size_t i = 0; i < t.size(); ++i) {
              Eigen::Vector3d d = linear * t[i].head<3>().cast<double>();
              d = d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitX();
              const float w = (t[i].w() < 0 ? -1.0f : 1.0f) * (flip ? -1.0f : 1.0f);
              mesh.tangents[base + i] = {float(d.x()), float(d.y()), float(d.z()), w};
            }
          } else {
            computeTangents(mesh, base, firstIndex);
          }
        }
      }
    }
    for (int child : node.children) visit(child, world);
    onPath[nodeIndex] = false;
    // Shared subtrees multiply: bound the total, not only each accessor.
    checkLimit(Limit::MeshTriangles, static_cast<double>(mesh.indices.size()) / 3, name, "",
               "triangles of one mesh file");
  };

  int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (!model.scenes.empty()) {
    for (int n : model.scenes.at(sceneIndex).nodes) visit(n, Eigen::Matrix4d::Identity());
  } else {
    for (int n = 0; n < int(model.nodes.size()); ++n) visit(n, Eigen::Matrix4d::Identity());
  }
  if (mesh.indices.empty()) throwInputError(name, "", "glTF file contains no triangles");
  if (!mesh.uvs.empty()) {  // primitives after the last one with UVs
    mesh.uvs.resize(mesh.positions.size(), Eigen::Vector2f::Zero());
    mesh.tangents.resize(mesh.positions.size(), Eigen::Vector4f(1, 0, 0, 1));
  }
  return mesh;
} catch (const std::out_of_range& e) {
  // model.*.at(i) with an index the file made up (found by fuzz/fuzz_gltf).
  throwInputError(file.string(), "", std::string("index out of range: ") + e.what());
}

TriangleMesh makeRectangleMesh(double width, double height) {
  TriangleMesh m;
  float hw = float(0.5 * width), hh = float(0.5 * height);
  m.positions = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  m.normals.assign(4, Eigen::Vector3f::UnitZ());
  m.indices = {0, 1, 2, 0, 2, 3};
  // The image upright seen from +z: u along +x, v = 0 at the top (+y).
  m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.tangents.assign(4, Eigen::Vector4f(1, 0, 0, 1));
  return m;
}

namespace {

// Appends a planar convex polygon (corners counter-clockwise seen from the
// side `normal` points to) as a triangle fan with its own vertices.
void addFace(TriangleMesh& m, const std::vector<Eigen::Vector3f>& corners,
             const Eigen::Vector3f& normal) {
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  for (const Eigen::Vector3f& c : corners) {
    m.positions.push_back(c);
    m.normals.push_back(normal);
  }
  for (std::uint32_t k = 1; k + 1 < corners.size(); ++k)
    m.indices.insert(m.indices.end(), {base, base + k, base + k + 1});
}

}  // namespace

TriangleMesh makeBoxMesh(double sx, double sy, double sz) {
  TriangleMesh m;
  const Eigen::Vector3f h(float(0.5 * sx), float(0.5 * sy), float(0.5 * sz));
  // Each face: its outward axis a (sign s), with u, v spanning it so that
  // u x v = s e_a (counter-clockwise seen from outside).
  for (int a = 0; a < 3; ++a)
    for (float s : {-1.0f, 1.0f}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[a] = s;
      Eigen::Vector3f u = Eigen::Vector3f::Zero(), v = Eigen::Vector3f::Zero();
      u[(a + 1) % 3] = h[(a + 1) % 3];
      v[(a + 2) % 3] = h[(a + 2) % 3];
      if (s < 0) std::swap(u, v);
      const Eigen::Vector3f c = n.cwiseProduct(h);
      addFace(m, {c - u - v, c + u - v, c + u + v, c - u + v}, n);
    }
  return m;
}

TriangleMesh makeCylinderMesh(double radius, double height, int segments) {
  TriangleMesh m;
  const float r = float(radius), hz = float(0.5 * height);
  std::vector<Eigen::Vector3f> top, bottom;
  for (int j = 0; j < segments; ++j) {
    const double phi = 2.0 * kPi * j / segments;
    const float c = float(std::cos(phi)), s = float(std::sin(phi));
    top.emplace_back(r * c, r * s, hz);
    bottom.emplace_back(r * c, r * s, -hz);
  }
  addFace(m, top, Eigen::Vector3f::UnitZ());
  addFace(m, {bottom.rbegin(), bottom.rend()}, -Eigen::Vector3f::UnitZ());
  // The mantle: smooth normals, one quad per segment.
  for (int j = 0; j <= segments; ++j) {
    const double phi = 2.0 * kPi * j / segments;
    const Eigen::Vector3f n(float(std::cos(phi)), float(std::sin(phi)), 0);
    m.positions.push_back(Eigen::Vector3f(r * n.x(), r * n.y(), -hz));
    m.normals.push_back(n);
    m.positions.push_back(Eigen::Vector3f(r * n.x(), r * n.y(), hz));
    m.normals.push_back(n);
  }
  const auto first = static_cast<std::uint32_t>(m.positions.size() - 2 * (segments + 1));
  for (int j = 0; j < segments; ++j) {
    const std::uint32_t a = first + 2 * j, b = a + 1, c = a + 2, d = a + 3;
    m.indices.insert(m.indices.end(), {a, c, d, a, d, b});
  }
  return m;
}

TriangleMesh makeSphereMesh(double radius, int rings, int segments) {
  TriangleMesh m;
  for (int i = 0; i <= rings; ++i) {
    double theta = kPi * i / rings;
    for (int j = 0; j <= segments; ++j) {
      double phi = 2.0 * kPi * j / segments;
      Eigen::Vector3f n(float(std::sin(theta) * std::cos(phi)), float(std::cos(theta)),
                        float(std::sin(theta) * std::sin(phi)));
      m.positions.push_back(n * float(radius));
      m.normals.push_back(n);
    }
  }
  auto at = [&](int i, int j) { return std::uint32_t(i * (segments + 1) + j); };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      // Counter-clockwise seen from outside.
      if (i > 0) m.indices.insert(m.indices.end(), {at(i, j), at(i, j + 1), at(i + 1, j)});
      if (i < rings - 1)
        m.indices.insert(m.indices.end(), {at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)});
    }
  }
  return m;
}

void transformMesh(TriangleMesh& mesh, const Eigen::Isometry3d& transform, double scale) {
  Eigen::Matrix3f r = transform.linear().cast<float>();
  Eigen::Vector3f t = transform.translation().cast<float>();
  for (auto& p : mesh.positions) p = r * (p * static_cast<float>(scale)) + t;
  for (auto& n : mesh.normals) n = (r * n).normalized();
  for (auto& t : mesh.tangents) t.head<3>() = (r * t.head<3>()).normalized();
}

}  // namespace projmark
