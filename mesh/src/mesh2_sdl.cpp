#include <charconv>
#include <stdexcept>

#include "povstream/mesh/marching_cubes.hpp"

namespace povstream::mesh {
namespace {

// POV-Ray keeps mesh vertices and normals in single precision: the shortest text that reads back as the
// same float loses nothing and keeps files small.
void put(std::string& s, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void put(std::string& s, std::uint32_t v) {
  char buf[16];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// Solver (x, y, z) -> POV-Ray <x, z, y>.
template <class V>
void put_vector(std::string& s, const V& v) {
  s += '<';
  put(s, float(v[0]));
  s += ',';
  put(s, float(v[2]));
  s += ',';
  put(s, float(v[1]));
  s += '>';
}

}  // namespace

std::string mesh2_sdl(const Mesh& mesh, std::string_view modifiers) {
  if (mesh.empty()) return {};
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
    throw std::invalid_argument("mesh2_sdl: " + std::to_string(mesh.normals.size()) + " normals for " +
                                std::to_string(mesh.vertices.size()) + " vertices");
  std::string s;
  s.reserve(64 + mesh.vertices.size() * (mesh.normals.empty() ? 32 : 64) + mesh.triangles.size() * 24 +
            modifiers.size());
  s += "mesh2 {\n  vertex_vectors {\n    ";
  put(s, std::uint32_t(mesh.vertices.size()));
  for (const auto& v : mesh.vertices) {
    s += ",\n    ";
    put_vector(s, v);
  }
  s += "\n  }\n";
  if (!mesh.normals.empty()) {
    s += "  normal_vectors {\n    ";
    put(s, std::uint32_t(mesh.normals.size()));
    for (const auto& n : mesh.normals) {
      s += ",\n    ";
      put_vector(s, n);
    }
    s += "\n  }\n";
  }
  s += "  face_indices {\n    ";
  put(s, std::uint32_t(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    s += ",\n    <";
    put(s, t[0]);
    s += ',';
    put(s, t[1]);
    s += ',';
    put(s, t[2]);
    s += '>';
  }
  s += "\n  }\n  inside_vector <";
  for (int k = 0; k < 3; ++k) {
    if (k) s += ", ";
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, kInsideVector[k]);
    s.append(buf, r.ptr);
  }
  s += ">\n";
  if (!modifiers.empty()) {
    s += "  ";
    s += modifiers;
    if (modifiers.back() != '\n') s += '\n';
  }
  s += "}\n";
  return s;
}

}  // namespace povstream::mesh
