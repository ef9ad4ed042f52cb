#pragma once
// The checkpoint of a run over MPI ranks (docs/checkpoints.md): each rank writes its own file,
// rank 0 a manifest that names them. The files of a checkpoint go into one of two slots
// (checkpoint_ranks/a_rNNNN.firn, b_rNNNN.firn), the other slot holding the one before; the
// manifest, written atomically once every rank has its file, is what makes the new set the
// checkpoint. A job killed at any moment leaves a manifest that names a whole set.
#include <firn/communicator.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace firn::scene {

/// The first tag of a manifest (a checkpoint file of one process starts "firn checkpoint").
inline constexpr const char* manifest_tag = "firn checkpoint over ranks";
/// The folder of the ranks' files, beside the manifest.
inline constexpr const char* rank_files_folder = "checkpoint_ranks";

struct RankCheckpoint {
  std::filesystem::path file;  ///< this rank's file
  std::string bytes;           ///< its content
  int slot = 0;                ///< the slot the manifest names
};

/// Whether `bytes` (a checkpoint.firn) is a manifest.
bool is_manifest(const std::string& bytes);
/// Every rank: writes `bytes` as its file in the slot other than `current_slot` (-1: none yet),
/// then rank 0 writes `manifest` naming the set. Returns the slot now current. Throws Error on
/// every rank when any rank failed (the last checkpoint stays whole).
int write_rank_checkpoint(Communicator& ranks, const std::filesystem::path& manifest, int current_slot,
                          std::int64_t step, const std::string& bytes);
/// Reads the manifest and this rank's file, checked against the size and hash the manifest
/// gives; throws SceneError (a message naming the files) when it cannot be resumed here.
RankCheckpoint read_rank_checkpoint(Communicator* ranks, const std::filesystem::path& manifest,
                                    const std::string& manifest_bytes);
/// Every rank removes its files; rank 0 the manifest and the folder.
void remove_rank_checkpoint(Communicator& ranks, const std::filesystem::path& manifest);

}  // namespace firn::scene
