// Metadata parsers for the z-stack reader, kept apart from libtiff so they can be tested on
// strings: the ImageJ ImageDescription ("ImageJ=...\nimages=...\n"), the OME-XML of an
// OME-TIFF (only what locates and calibrates planes: Pixels, Channel, TiffData, UUID),
// length units, and the natural ordering of slice file names. All parsers are linear in
// their input and treat malformed text as absent metadata or a clear lfc::Error, never UB.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lfc::io::detail {

/// The parts of ImageJ's ImageDescription the reader uses. Counts absent from the text are
/// 0; spacing absent is 0.
struct ImageJMeta {
  std::string version;
  std::int64_t images = 0, channels = 0, slices = 0, frames = 0;
  bool hyperstack = false;
  double spacing = 0.0;  ///< z step in `unit`
  std::string unit;      ///< decoded ("\u00B5m" becomes "µm"); empty when uncalibrated
};

/// Parses an ImageJ description; nullopt when `text` does not start with "ImageJ=".
std::optional<ImageJMeta> parse_imagej_description(const std::string& text);

/// One OME TiffData element.
struct OmeTiffData {
  std::int64_t ifd = 0, first_z = 0, first_c = 0, first_t = 0, plane_count = 0;
  bool has_ifd = false, has_plane_count = false;
  std::string file_name;  ///< UUID FileName, empty when absent
  std::string uuid;       ///< the UUID element's text ("urn:uuid:..."), empty when absent
};

/// The first OME Image's Pixels element.
struct OmeMeta {
  std::int64_t size_x = 0, size_y = 0, size_z = 1, size_c = 1, size_t = 1;
  std::string dimension_order = "XYZCT";
  std::string type;                                             ///< "uint16", "float", ...
  double physical_x = 0.0, physical_y = 0.0, physical_z = 0.0;  ///< 0 when absent
  std::string unit_x = "µm", unit_y = "µm", unit_z = "µm";
  std::int64_t samples_per_pixel = 1;  ///< of the first Channel
  std::vector<OmeTiffData> tiff_data;
  std::int64_t image_count = 0;  ///< Image elements (series) in the document
  std::string root_uuid;         ///< the OME element's UUID: this file's identity
};

/// Parses OME-XML; nullopt when the text has no OME root element. Throws lfc::Error (without
/// file name) when the OME document lacks a usable Pixels element.
std::optional<OmeMeta> parse_ome_xml(const std::string& text);

/// Plane lookup for an OME stack: IFD of plane (z, c, t), or -1 when no IFD is given.
/// A plane stored in another file of a multi-file set has its IFD in that file, and
/// `other_file` / `other_uuid` (empty for planes of this file) name that file.
struct OmePlaneMap {
  std::int64_t size_z = 1, size_c = 1, size_t = 1;
  std::vector<std::int64_t> ifd;        ///< indexed by z + size_z * (c + size_c * t)
  std::vector<std::string> other_file;  ///< empty, or one entry per plane
  std::vector<std::string> other_uuid;  ///< as other_file
  std::size_t index(std::int64_t z, std::int64_t c, std::int64_t t) const {
    return std::size_t(z + size_z * (c + size_c * t));
  }
  std::int64_t at(std::int64_t z, std::int64_t c, std::int64_t t) const {
    return ifd[index(z, c, t)];
  }
  bool in_other_file(std::size_t i) const {
    return !other_file.empty() && (!other_file[i].empty() || !other_uuid[i].empty());
  }
};

/// Builds the plane map. `channels_in_pages` is SizeC divided by the samples per pixel
/// (channels stored as samples share a page). A TiffData is in this file when its UUID is
/// the document's root UUID, whatever its FileName says (files get renamed); without UUIDs
/// to compare, when its FileName is absent or `this_file` (the file's basename).
/// Throws lfc::Error on an invalid DimensionOrder or sizes.
OmePlaneMap build_ome_plane_map(const OmeMeta& meta, std::int64_t channels_in_pages,
                                const std::string& this_file);

/// Multiplier from `unit` to micron (e.g. "nm" -> 0.001); nullopt when `unit` is not a known
/// length ("pixel", "", unknown words).
std::optional<double> micron_per_unit(const std::string& unit);

/// Natural order of file names: digit runs compare by value ("z2" < "z10"), other text
/// case-insensitively; ties fall back to plain comparison.
bool natural_less(const std::string& a, const std::string& b);

}  // namespace lfc::io::detail
