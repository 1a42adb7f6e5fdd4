// Metadata parsers of the z-stack reader on strings: ImageJ descriptions, OME-XML (prefixes,
// entities, comments, malformed text), OME plane maps for each DimensionOrder and TiffData
// form, length units, and the natural order of file names.
#include "vtklfc/io/zstack_metadata.h"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc::io::detail {
namespace {

TEST(ZStackMetadata, ImageJDescription) {
  const auto m = parse_imagej_description(
      "ImageJ=1.53f\nimages=24\nchannels=2\nslices=4\nframes=3\nhyperstack=true\nunit=\\u00B5m\n"
      "spacing=0.3876\nloop=false\nmin=73.0\nmax=2277.0\n");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->version, "1.53f");
  EXPECT_EQ(m->images, 24);
  EXPECT_EQ(m->channels, 2);
  EXPECT_EQ(m->slices, 4);
  EXPECT_EQ(m->frames, 3);
  EXPECT_TRUE(m->hyperstack);
  EXPECT_EQ(m->unit, "\xC2\xB5m");
  EXPECT_DOUBLE_EQ(m->spacing, 0.3876);
  EXPECT_FALSE(parse_imagej_description("Created by Fiji\nImageJ=1.5"));
  EXPECT_FALSE(parse_imagej_description(""));
}

TEST(ZStackMetadata, ImageJDescriptionIgnoresGarbageValues) {
  const auto m = parse_imagej_description(
      "ImageJ=\nimages=-5\nslices=99999999999999999999\nspacing=nan\nchannels=2x\nframes=\nunit="
      "\\u00");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->images, 0);
  EXPECT_EQ(m->slices, 0);
  EXPECT_EQ(m->channels, 0);
  EXPECT_EQ(m->frames, 0);
  EXPECT_EQ(m->spacing, 0.0);
  EXPECT_EQ(m->unit, "\\u00");
}

TEST(ZStackMetadata, OmeXmlWithPrefixesEntitiesAndComments) {
  const std::string xml =
      "<?xml version=\"1.0\"?><!-- <Pixels SizeX=\"999\"/> -->"
      "<ome:OME xmlns:ome=\"x\" UUID=\"urn:uuid:root-1\"><ome:Image ID=\"Image:0\" Name=\"a &amp; b\">"
      "<ome:Pixels SizeX='174' SizeY=\"193\" SizeZ=\"7\" SizeC=\"2\" SizeT=\"3\" "
      "DimensionOrder=\"XYZTC\" Type=\"uint16\" PhysicalSizeX=\"0.065\" "
      "PhysicalSizeXUnit=\"&#181;m\" "
      "PhysicalSizeZ=\"300\" PhysicalSizeZUnit=\"nm\">"
      "<ome:Channel ID=\"c0\" SamplesPerPixel=\"1\"/>"
      "<ome:TiffData IFD=\"4\" FirstZ=\"1\" PlaneCount=\"2\"><ome:UUID FileName=\"f "
      "&quot;1&quot;.tif\"> urn:uuid:a&amp;b </ome:UUID></ome:TiffData>"
      "<ome:TiffData/>"
      "</ome:Pixels></ome:Image><ome:Image ID=\"Image:1\"><ome:Pixels SizeX=\"1\" "
      "SizeY=\"1\"/></ome:Image></ome:OME>";
  const auto m = parse_ome_xml(xml);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->size_x, 174);
  EXPECT_EQ(m->size_y, 193);
  EXPECT_EQ(m->size_z, 7);
  EXPECT_EQ(m->size_c, 2);
  EXPECT_EQ(m->size_t, 3);
  EXPECT_EQ(m->dimension_order, "XYZTC");
  EXPECT_EQ(m->type, "uint16");
  EXPECT_DOUBLE_EQ(m->physical_x, 0.065);
  EXPECT_EQ(m->physical_y, 0.0);
  EXPECT_EQ(m->unit_x, "\xC2\xB5m");
  EXPECT_EQ(m->unit_z, "nm");
  EXPECT_EQ(m->image_count, 2);
  ASSERT_EQ(m->tiff_data.size(), 2u);
  EXPECT_EQ(m->tiff_data[0].ifd, 4);
  EXPECT_TRUE(m->tiff_data[0].has_ifd);
  EXPECT_EQ(m->tiff_data[0].first_z, 1);
  EXPECT_EQ(m->tiff_data[0].plane_count, 2);
  EXPECT_EQ(m->tiff_data[0].file_name, "f \"1\".tif");
  EXPECT_EQ(m->tiff_data[0].uuid, "urn:uuid:a&b");  // the element's text, trimmed
  EXPECT_EQ(m->root_uuid, "urn:uuid:root-1");
  EXPECT_FALSE(m->tiff_data[1].has_ifd);
}

TEST(ZStackMetadata, OmeXmlMalformedIsAbsentOrAnError) {
  EXPECT_FALSE(parse_ome_xml("ImageJ=1.53"));
  EXPECT_FALSE(parse_ome_xml("<OMEGA/>"));
  EXPECT_THROW(parse_ome_xml("<OME><Image><Pixels SizeX=\"0\" SizeY=\"3\"/></Image></OME>"), Error);
  EXPECT_THROW(parse_ome_xml("<OME><Image></Image></OME>"), Error);
  EXPECT_THROW(parse_ome_xml("<OME><Image><Pixels SizeX=\"-3\" SizeY=\"3\"/></Image></OME>"),
               Error);
  // Unterminated text ends the scan without reading past the end.
  EXPECT_THROW(parse_ome_xml("<OME><Image><Pixels SizeX=\"3"), Error);
  EXPECT_NO_THROW(parse_ome_xml("<OME><Image><Pixels SizeX=\"3\" SizeY=\"3\"/><!-- unterminated"));
}

TEST(ZStackMetadata, OmePlaneMapFollowsDimensionOrder) {
  OmeMeta m;
  m.size_x = m.size_y = 4;
  m.size_z = 3;
  m.size_c = 2;
  m.size_t = 2;
  for (const std::string order : {"XYZCT", "XYCZT", "XYTZC", "XYZTC", "XYCTZ", "XYTCZ"}) {
    m.dimension_order = order;
    const OmePlaneMap map = build_ome_plane_map(m, 2, "f.tif");
    // Expected index: letters after XY, fastest first.
    std::vector<std::int64_t> seen;
    for (std::int64_t t = 0; t < 2; ++t)
      for (std::int64_t c = 0; c < 2; ++c)
        for (std::int64_t z = 0; z < 3; ++z) {
          std::int64_t idx = 0, mul = 1;
          for (char d : order.substr(2)) {
            const std::int64_t v = d == 'Z' ? z : d == 'C' ? c : t, n = d == 'Z' ? 3 : 2;
            idx += v * mul;
            mul *= n;
          }
          EXPECT_EQ(map.at(z, c, t), idx) << order << " z" << z << " c" << c << " t" << t;
          seen.push_back(map.at(z, c, t));
        }
    std::sort(seen.begin(), seen.end());
    for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], std::int64_t(i));
  }
  m.dimension_order = "XYZZT";
  EXPECT_THROW(build_ome_plane_map(m, 2, "f.tif"), Error);
}

TEST(ZStackMetadata, OmeTiffDataPlaneCountDefaults) {
  OmeMeta m;
  m.size_x = m.size_y = 4;
  m.size_z = 4;
  m.dimension_order = "XYZCT";
  // A TiffData without IFD covers every plane from its start.
  m.tiff_data = {OmeTiffData{}};
  OmePlaneMap map = build_ome_plane_map(m, 1, "f.tif");
  for (int z = 0; z < 4; ++z) EXPECT_EQ(map.at(z, 0, 0), z);
  // With IFD and no PlaneCount it covers one plane; others stay unmapped.
  OmeTiffData one;
  one.ifd = 9;
  one.has_ifd = true;
  one.first_z = 2;
  m.tiff_data = {one};
  map = build_ome_plane_map(m, 1, "f.tif");
  EXPECT_EQ(map.at(2, 0, 0), 9);
  EXPECT_EQ(map.at(1, 0, 0), -1);
  EXPECT_EQ(map.at(3, 0, 0), -1);
  // A plane in another file.
  one.file_name = "g.tif";
  m.tiff_data = {one};
  map = build_ome_plane_map(m, 1, "f.tif");
  EXPECT_TRUE(map.in_other_file(map.index(2, 0, 0)));
  EXPECT_EQ(map.other_file[map.index(2, 0, 0)], "g.tif");
  EXPECT_EQ(map.at(2, 0, 0), 9);  // the IFD in that file
  // The same TiffData whose UUID is the root UUID is this file, whatever its FileName.
  one.uuid = "urn:uuid:1234";
  m.root_uuid = "urn:uuid:1234";
  m.tiff_data = {one};
  map = build_ome_plane_map(m, 1, "renamed.tif");
  EXPECT_FALSE(map.in_other_file(map.index(2, 0, 0)));
  EXPECT_EQ(map.at(2, 0, 0), 9);
  // A UUID of another file means another file even when the FileName matches.
  one.uuid = "urn:uuid:5678";
  one.file_name = "f.tif";
  m.tiff_data = {one};
  map = build_ome_plane_map(m, 1, "f.tif");
  EXPECT_TRUE(map.in_other_file(map.index(2, 0, 0)));
  EXPECT_EQ(map.other_uuid[map.index(2, 0, 0)], "urn:uuid:5678");
  one.uuid.clear();
  one.file_name.clear();
  m.root_uuid.clear();
  // A huge PlaneCount is clipped to the declared planes.
  OmeTiffData many;
  many.has_plane_count = true;
  many.plane_count = std::int64_t(1) << 40;
  m.tiff_data = {many};
  map = build_ome_plane_map(m, 1, "f.tif");
  EXPECT_EQ(map.at(3, 0, 0), 3);
  // Absurd sizes are refused rather than allocated.
  m.size_z = std::int64_t(1) << 30;
  EXPECT_THROW(build_ome_plane_map(m, 1, "f.tif"), Error);
}

TEST(ZStackMetadata, LengthUnitsToMicron) {
  EXPECT_EQ(micron_per_unit("micron"), 1.0);
  EXPECT_EQ(micron_per_unit("\xC2\xB5m"), 1.0);
  EXPECT_EQ(micron_per_unit("\xB5m"), 1.0);
  EXPECT_EQ(micron_per_unit(" um "), 1.0);
  EXPECT_EQ(micron_per_unit("nm"), 1e-3);
  EXPECT_EQ(micron_per_unit("mm"), 1e3);
  EXPECT_EQ(micron_per_unit("cm"), 1e4);
  EXPECT_EQ(micron_per_unit("inch"), 25400.0);
  EXPECT_EQ(micron_per_unit("\xC3\x85"), 1e-4);
  EXPECT_FALSE(micron_per_unit("pixel"));
  EXPECT_FALSE(micron_per_unit(""));
  EXPECT_FALSE(micron_per_unit("furlong"));
}

TEST(ZStackMetadata, NaturalOrder) {
  std::vector<std::string> names = {"z10.tif", "z2.tif",   "z1.tif",   "Z3.tif",  "z002.tif",
                                    "a.tif",   "z100.tif", "z20b.tif", "z20a.tif"};
  std::sort(names.begin(), names.end(), natural_less);
  const std::vector<std::string> want = {"a.tif",   "z1.tif",   "z002.tif", "z2.tif",  "Z3.tif",
                                         "z10.tif", "z20a.tif", "z20b.tif", "z100.tif"};
  EXPECT_EQ(names, want);
  EXPECT_FALSE(natural_less("x", "x"));
  EXPECT_TRUE(natural_less("x", "x1"));
  EXPECT_TRUE(natural_less("img_99999999999999999999998", "img_99999999999999999999999"));
}

}  // namespace
}  // namespace lfc::io::detail
