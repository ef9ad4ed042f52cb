// The checkpoint of a run over MPI ranks: see checkpoint_ranks.hpp.
#include "scene/checkpoint_ranks.hpp"

#include "scene/checkpoint.hpp"
#include "scene/scene.hpp"

#include <firn/io.hpp>
#include <firn/state_stream.hpp>
#include <firn/types.hpp>

#include <cstdio>

namespace fs = std::filesystem;

namespace firn::scene {

namespace {

constexpr std::uint32_t manifest_version = 1;

/// FNV-1a over the bytes: the manifest's check that a rank's file is the one it names.
std::uint64_t bytes_hash(const std::string& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

fs::path rank_file(const fs::path& manifest, int slot, int rank) {
  char name[32];
  std::snprintf(name, sizeof name, "%c_r%04d.firn", slot == 0 ? 'a' : 'b', rank);
  return manifest.parent_path() / rank_files_folder / name;
}

}  // namespace

bool is_manifest(const std::string& bytes) {
  try {
    StateReader in(bytes, "");
    return in.text() == manifest_tag;
  } catch (const std::exception&) {
    return false;
  }
}

int write_rank_checkpoint(Communicator& ranks, const fs::path& manifest, int current_slot, std::int64_t step,
                          const std::string& bytes) {
  const int slot = current_slot == 0 ? 1 : 0;
  const int n = ranks.size(), me = ranks.rank();
  const fs::path file = rank_file(manifest, slot, me);
  std::string failure;
  try {
    std::error_code error;
    fs::create_directories(file.parent_path(), error);
    io::write_file_atomically(file, bytes);
  } catch (const std::exception& e) {
    failure = e.what();
  }
  // Every rank learns every file's size and hash, and whether any failed.
  std::vector<std::uint64_t> facts(2 * static_cast<std::size_t>(n) + 1, 0);
  facts[2 * static_cast<std::size_t>(me)] = bytes.size();
  facts[2 * static_cast<std::size_t>(me) + 1] = bytes_hash(bytes);
  facts.back() = failure.empty() ? 0 : 1;
  ranks.sum(facts.data(), static_cast<int>(facts.size()));
  if (facts.back() != 0)
    throw Error("checkpoint not written on " + std::to_string(facts.back()) + " of " + std::to_string(n) +
                " ranks, the run stops (the last checkpoint, if any, is kept)" +
                (failure.empty() ? std::string() : ": " + failure));
  std::uint64_t manifest_failed = 0;
  if (me == 0) {
    StateWriter out;
    out.tag(manifest_tag);
    out.value(manifest_version);
    out.value<std::int32_t>(n);
    out.value<std::int32_t>(slot);
    out.value(step);
    for (int r = 0; r < n; ++r) {
      out.text(rank_file(manifest, slot, r).filename().string());
      out.value(facts[2 * static_cast<std::size_t>(r)]);
      out.value(facts[2 * static_cast<std::size_t>(r) + 1]);
    }
    out.tag("end");
    try {
      io::write_file_atomically(manifest, out.bytes());
    } catch (const std::exception& e) {
      failure = e.what();
      manifest_failed = 1;
    }
  }
  ranks.sum(&manifest_failed, 1);
  if (manifest_failed)
    throw Error("checkpoint not written, the run stops (the last checkpoint, if any, is kept): the manifest " +
                manifest.string() + (failure.empty() ? std::string() : ": " + failure));
  return slot;
}

RankCheckpoint read_rank_checkpoint(Communicator* ranks, const fs::path& manifest, const std::string& manifest_bytes) {
  StateReader in(manifest_bytes, manifest.string());
  in.tag(manifest_tag);
  if (const auto version = in.value<std::uint32_t>(); version != manifest_version)
    throw SceneError(manifest.string() + ": the manifest of another Firn version (" + std::to_string(version) +
                     "): cannot resume it");
  const int n = in.value<std::int32_t>();
  const int slot = in.value<std::int32_t>();
  const auto step = in.value<std::int64_t>();
  const int here = ranks ? ranks->size() : 0;
  if (n != here)
    throw SceneError("cannot resume: " + manifest.string() + " is the checkpoint of a run over " + std::to_string(n) +
                     " MPI ranks (step " + std::to_string(step) + "), this run is " +
                     (here == 0 ? std::string("one process without mpirun") : "over " + std::to_string(here) + " ranks") +
                     ": resume it with mpirun -np " + std::to_string(n) + " (docs/cluster.md)");
  std::string name;
  std::uint64_t size = 0, hash = 0;
  for (int r = 0; r < n; ++r) {
    std::string file = in.text();
    const auto s = in.value<std::uint64_t>();
    const auto h = in.value<std::uint64_t>();
    if (r == ranks->rank()) name = std::move(file), size = s, hash = h;
  }
  in.tag("end");
  RankCheckpoint loaded;
  loaded.file = manifest.parent_path() / rank_files_folder / name;
  loaded.bytes = read_checkpoint_file(loaded.file, ", a rank's part of the checkpoint");
  loaded.slot = slot;
  if (loaded.bytes.size() != size || bytes_hash(loaded.bytes) != hash)
    throw SceneError("cannot resume: " + loaded.file.string() + " is not the file " + manifest.string() +
                     " names for rank " + std::to_string(ranks->rank()) + " (" + std::to_string(loaded.bytes.size()) +
                     " bytes, the manifest says " + std::to_string(size) + "): damaged, or from another checkpoint");
  return loaded;
}

void remove_rank_checkpoint(Communicator& ranks, const fs::path& manifest) {
  std::error_code error;
  for (int slot : {0, 1}) fs::remove(rank_file(manifest, slot, ranks.rank()), error);
  std::uint64_t done = 1;
  ranks.sum(&done, 1);  // every rank's files are gone before rank 0 removes the folder
  if (ranks.rank() != 0) return;
  fs::remove(manifest, error);
  fs::remove(manifest.parent_path() / rank_files_folder, error);
}

}  // namespace firn::scene
