#include "vtklfc/io/html_page.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace {

std::string b64(const std::string& s) {
  return lfc::io::base64_encode(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

TEST(HtmlPage, Base64MatchesRfc4648Vectors) {
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foob"), "Zm9vYg==");
  EXPECT_EQ(b64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
  const std::vector<std::uint8_t> high{0xff, 0xfe, 0x00};
  EXPECT_EQ(lfc::io::base64_encode(high), "//4A");
}

TEST(HtmlPage, DataUriEmbedsTheFileAndNamesAMissingOne) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("lfc_html_page_" + std::to_string(::getpid())))
          .string();
  std::ofstream(path, std::ios::binary) << "foobar";
  EXPECT_EQ(lfc::io::file_data_uri(path), "data:image/png;base64,Zm9vYmFy");
  std::filesystem::remove(path);
  try {
    lfc::io::file_data_uri(path);
    FAIL();
  } catch (const lfc::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(HtmlPage, DocumentForbidsFetchesAndChecksItsImages) {
  const std::string h = lfc::io::html_document("A <title>", "<p>body</p>");
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(h.find("<title>A &lt;title&gt;</title>"), std::string::npos);
  EXPECT_NE(h.find("default-src 'none'; img-src data:"), std::string::npos);
  EXPECT_NE(h.find("<p>body</p>"), std::string::npos);
  EXPECT_NE(h.find("data-images-ok"), std::string::npos);
  EXPECT_NE(h.find("naturalWidth"), std::string::npos);
  EXPECT_EQ(h.find("http://"), std::string::npos);
  EXPECT_EQ(h.find("https://"), std::string::npos);
}

}  // namespace
