// Reading a tool mesh with assimp (TriangleMesh::load): the format, assimp's reason when it
// refuses a file, and the checks that keep a malformed file from reaching the post-processing
// steps that abort on it.
#include <firn/mesh.hpp>

#include <assimp/Importer.hpp>
#include <assimp/importerdesc.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

namespace firn {

namespace {

/// The format of a mesh file as a user would name it: "PLY, binary", "STL, ASCII", "OBJ".
std::string mesh_format(const std::string& path, const Assimp::Importer& importer) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::ifstream in(path, std::ios::binary);
  std::string head(512, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (ext == ".ply") {
    if (head.find("format ascii") != std::string::npos) return "PLY, ASCII";
    if (head.find("format binary") != std::string::npos) return "PLY, binary";
    return "PLY";
  }
  if (ext == ".stl") {
    // As assimp decides: ASCII when it starts with "solid" and its size is not that of a binary STL.
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    std::uint32_t count = 0;
    if (head.size() >= 84) std::memcpy(&count, head.data() + 80, sizeof count);
    const bool binary_size = !ec && size == 84 + 50 * static_cast<std::uintmax_t>(count);
    return head.rfind("solid", 0) == 0 && !binary_size ? "STL, ASCII" : "STL, binary";
  }
  if (ext == ".obj") return "OBJ";
  const std::size_t k = ext.empty() ? std::string::npos : importer.GetImporterIndex(ext.c_str());
  if (k != std::string::npos && k < importer.GetImporterCount()) return importer.GetImporterInfo(k)->mName;
  return ext.empty() ? "no extension" : ext.substr(1);
}

/// The line number of the first "comment" line after an ASCII PLY's header (0: none).
std::size_t ply_comment_in_data(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  bool header = true;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (header) header = line.rfind("end_header", 0) != 0;
    else if (line.rfind("comment", 0) == 0) return number;
  }
  return 0;
}

}  // namespace

TriangleMesh TriangleMesh::load(const std::string& path, double scale, MeshReport* report) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("mesh file '" + path + "' does not exist");
  if (!fs::is_regular_file(path, ec)) throw Error("mesh file '" + path + "' is not a regular file");
  if (!(scale > 0) || !std::isfinite(scale)) throw Error("mesh file '" + path + "': scale must be > 0");
  Assimp::Importer importer;
  const std::string format = mesh_format(path, importer);
  auto unreadable = [&](const std::string& why) {
    return Error("mesh file '" + path + "' (" + format + ") could not be read: " + why);
  };
  // Points and lines are not surfaces: drop them rather than fail on them.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Debian's assimp is built with its asserts on (its log calls itself "debug"): a
  // post-processing step handed a mesh it does not expect aborts the process instead of
  // failing. TriangulateProcess does so for a face without vertices (what a PLY 'comment'
  // line inside the face list becomes): the mesh is then marked as holding polygons but
  // has none; SortByPType alone crashes on the same file (a bus error, not an assert), and
  // ValidateDataStructure lets such a face pass. So the file is read and validated first (ValidateDataStructure: indices in
  // range, counts consistent), the faces are checked and the primitive types set from
  // them, and only then do the post-processing steps run. Checking beforehand is enough
  // for the formats Firn is tested with and costs nothing; loading in a forked child
  // would also survive asserts not yet known, but forking a process that holds OpenMP
  // threads and a large packing is neither cheap nor safe.
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (!scene) throw unreadable(importer.GetErrorString());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    aiMesh* mesh = scene->mMeshes[m];
    unsigned types = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices == 0 || !face.mIndices) {
        std::string why = "face " + std::to_string(f + 1) + " of " + std::to_string(mesh->mNumFaces) +
                          (scene->mNumMeshes > 1 ? " in mesh " + std::to_string(m + 1) : std::string()) +
                          " has no vertices";
        if (format == "PLY, ASCII")
          if (const std::size_t line = ply_comment_in_data(path))
            why += " (line " + std::to_string(line) + " is a 'comment' line among the data: PLY allows comments "
                   "only in the header; remove it)";
        throw unreadable(why);
      }
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw unreadable("face " + std::to_string(f + 1) + " refers to vertex " + std::to_string(face.mIndices[k]) +
                           " of " + std::to_string(mesh->mNumVertices));
      types |= face.mNumIndices == 1   ? aiPrimitiveType_POINT
               : face.mNumIndices == 2 ? aiPrimitiveType_LINE
               : face.mNumIndices == 3 ? aiPrimitiveType_TRIANGLE
                                       : aiPrimitiveType_POLYGON;
    }
    mesh->mPrimitiveTypes = types;
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType |
                                       aiProcess_ValidateDataStructure);
  if (!scene) throw unreadable(importer.GetErrorString());
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto base = static_cast<Index>(vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& x = mesh->mVertices[v];
      vertices.emplace_back(scale * static_cast<double>(x.x), scale * static_cast<double>(x.y),
                            scale * static_cast<double>(x.z));
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      triangles.push_back(Triangle{base + static_cast<Index>(face.mIndices[0]), base + static_cast<Index>(face.mIndices[1]),
                                   base + static_cast<Index>(face.mIndices[2])});
    }
  }
  return TriangleMesh(std::move(vertices), triangles, "mesh file '" + path + "' (" + format + ")", report);
}

}  // namespace firn
