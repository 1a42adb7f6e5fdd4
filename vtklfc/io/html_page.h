// Self-contained HTML pages (the SSIM comparison report): images embedded as data: URIs,
// charts as inline SVG, a Content-Security-Policy that forbids every network fetch, and an
// inline script that, once the page has loaded, records on <body> how many of its images
// decoded (data-images-ok="N/M"), so that a headless browser can check the page.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lfc::io {

/// RFC 4648 base64 with padding.
std::string base64_encode(const std::uint8_t* data, std::size_t size);
std::string base64_encode(const std::vector<std::uint8_t>& bytes);

/// "data:<mime>;base64,..." of a file's bytes; throws lfc::Error naming the file when it
/// cannot be read.
std::string file_data_uri(const std::string& path, const std::string& mime = "image/png");

/// The whole document: <!DOCTYPE html>, the title, the page's style sheet, the no-network
/// policy, `body_html` and the image check.
std::string html_document(const std::string& title, const std::string& body_html);

}  // namespace lfc::io
