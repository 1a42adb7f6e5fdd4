#include "vtklfc/io/html_page.h"

#include <fstream>
#include <iterator>

#include "vtklfc/core/error.h"
#include "vtklfc/io/svg_chart.h"

namespace lfc::io {

std::string base64_encode(const std::uint8_t* d, std::size_t n) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const std::uint32_t v = (std::uint32_t(d[i]) << 16) | (std::uint32_t(d[i + 1]) << 8) | d[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i < n) {
    const bool two = i + 1 < n;
    const std::uint32_t v = (std::uint32_t(d[i]) << 16) | (two ? std::uint32_t(d[i + 1]) << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string base64_encode(const std::vector<std::uint8_t>& bytes) {
  return base64_encode(bytes.data(), bytes.size());
}

std::string file_data_uri(const std::string& path, const std::string& mime) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read for embedding in the page");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path + ": read error while embedding it in the page");
  return "data:" + mime + ";base64," + base64_encode(bytes);
}

std::string html_document(const std::string& title, const std::string& body_html) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing may be fetched: images are data: URIs, style and script are inline.
  h += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
       "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  h += "<title>" + xml_escape(title) + "</title>\n";
  h += R"(<style>
body { font-family: sans-serif; margin: 24px auto; max-width: 1280px; color: #222; line-height: 1.4; }
h1 { font-size: 24px; } h2 { font-size: 20px; margin-top: 32px; border-bottom: 1px solid #ccc; }
h3 { font-size: 16px; margin-top: 20px; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.front td { background: #eef7ee; }
.failed { color: #b00020; font-weight: bold; }
.better { background: #d9f2d9; } .worse { background: #f9d6d6; } .changed { background: #fff3c4; }
.note { color: #555; font-size: 13px; }
.triplet { display: flex; gap: 8px; align-items: flex-start; margin-bottom: 12px; }
.triplet figure { margin: 0; } .triplet img { width: 360px; max-height: 360px; object-fit: contain;
  background: #000; border: 1px solid #ccc; image-rendering: pixelated; }
figcaption { font-size: 12px; color: #444; }
.flex { display: flex; gap: 16px; flex-wrap: wrap; align-items: flex-start; }
code { background: #f4f4f4; padding: 1px 3px; }
</style>
</head>
)";
  h += "<body data-images-ok=\"pending\">\n" + body_html;
  // After load: how many images decoded, for headless checks (and a visible warning).
  h += R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i)
    if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok;
  document.body.setAttribute('data-images-ok', ok + '/' + imgs.length);
  if (ok !== imgs.length) {
    var p = document.createElement('p');
    p.className = 'failed';
    p.textContent = (imgs.length - ok) + ' of ' + imgs.length + ' images did not load';
    document.body.insertBefore(p, document.body.firstChild);
  }
});
</script>
</body>
</html>
)";
  return h;
}

}  // namespace lfc::io
