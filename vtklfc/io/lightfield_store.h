// The on-disk light field: a folder holding
//   manifest.json  format and version, parameterization and surface U, every camera,
//                  texel and page size, volume bounds, transfer-function id and hash,
//                  and the sizes and checksums of the two binary files;
//   pages.bin      the full-resolution page index (missing / EMPTY / slot) and only the
//                  non-empty pages' texels, each with a checksum;
//   fallback.bin   the fallback light field's dense images, each with a checksum.
// A store is written to DIR.tmp-<pid>-<n> and renamed into place (exchanged atomically
// with an existing DIR), so a reader never sees a half-written store. Reading checks
// everything and names the file and what is wrong: truncated, corrupt, unsupported
// version, or built for another volume or transfer function.
#pragma once

#include <optional>
#include <string>

#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/volume.h"

namespace lfc::io {

/// Version of the store layout written by this code; readers refuse other versions.
constexpr int kLightFieldStoreVersion = 1;

/// What the stored texels were rendered with (beyond geometry): they are only valid for
/// the same transfer function and rendering settings.
struct LightFieldMetadata {
  std::string transfer_function_id;    ///< human-readable name
  std::string transfer_function_hash;  ///< digest of the transfer function and settings
};

/// A light field with its texels in host memory.
struct StoredLightField {
  LightField light_field;
  PageStore pages;
  FallbackLightField fallback;
  LightFieldMetadata metadata;
};

/// Checks a reader can ask for; unset ones are not checked.
struct LightFieldExpectation {
  std::optional<Box> volume_bounds;  ///< compared with a relative tolerance of 1e-9
  std::optional<std::string> transfer_function_hash;
  std::optional<Parameterization> parameterization;
};

/// Writes the store folder `dir` (its parent must exist). An existing store at `dir` is
/// replaced atomically when `overwrite`, else it is an error. Throws lfc::Error.
void write_light_field_store(const std::string& dir, const LightField& lf, const PageStore& pages,
                             const FallbackLightField& fallback, const LightFieldMetadata& meta,
                             bool overwrite = true);

/// Reads and verifies a store folder. Throws lfc::Error naming the file and the problem.
StoredLightField read_light_field_store(const std::string& dir,
                                        const LightFieldExpectation& expect = {});

}  // namespace lfc::io
