#include "vtklfc/io/zstack_metadata.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <utility>

#include "vtklfc/core/error.h"

namespace lfc::io::detail {

namespace {

// Counts beyond this are refused as metadata: no real stack has 2^40 planes, and keeping
// products of three such counts below 2^63 makes overflow checks simple.
constexpr std::int64_t kMaxCount = std::int64_t(1) << 40;

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

bool parse_count(const std::string& text, std::int64_t& out) {
  const std::string t = trim(text);
  if (t.empty() || t.size() > 18) return false;
  std::int64_t v = 0;
  for (char ch : t) {
    if (ch < '0' || ch > '9') return false;
    v = v * 10 + (ch - '0');
  }
  if (v > kMaxCount) return false;
  out = v;
  return true;
}

bool parse_real(const std::string& text, double& out) {
  const std::string t = trim(text);
  if (t.empty() || t.size() > 64) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v)) return false;
  out = v;
  return true;
}

void append_utf8(std::string& out, unsigned long cp) {
  if (cp < 0x80) {
    out += char(cp);
  } else if (cp < 0x800) {
    out += char(0xC0 | (cp >> 6));
    out += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += char(0xE0 | (cp >> 12));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  } else if (cp < 0x110000) {
    out += char(0xF0 | (cp >> 18));
    out += char(0x80 | ((cp >> 12) & 0x3F));
    out += char(0x80 | ((cp >> 6) & 0x3F));
    out += char(0x80 | (cp & 0x3F));
  }
}

// ImageJ writes non-ASCII unit characters as Java escapes ("\u00B5m").
std::string decode_java_escapes(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 6 <= s.size() && s[i + 1] == 'u') {
      unsigned long cp = 0;
      bool ok = true;
      for (std::size_t k = 2; ok && k < 6; ++k) {
        const char c = s[i + k];
        if (!std::isxdigit(static_cast<unsigned char>(c)))
          ok = false;
        else
          cp = cp * 16 + unsigned(std::isdigit(static_cast<unsigned char>(c))
                                      ? c - '0'
                                      : (std::tolower(c) - 'a' + 10));
      }
      if (ok) {
        append_utf8(out, cp);
        i += 5;
        continue;
      }
    }
    out += s[i];
  }
  return out;
}

// ---- a minimal XML tag scanner: enough for OME's attributes, linear, never recursive ----

struct XmlTag {
  std::string name;  // local name (namespace prefix removed)
  bool closing = false;
  bool self_closing = false;
  std::vector<std::pair<std::string, std::string>> attrs;

  const std::string* attr(const char* key) const {
    for (const auto& kv : attrs)
      if (kv.first == key) return &kv.second;
    return nullptr;
  }
};

std::string local_name(const std::string& qname) {
  const auto colon = qname.rfind(':');
  return colon == std::string::npos ? qname : qname.substr(colon + 1);
}

std::string decode_entities(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const auto semi = s.find(';', i);
    if (semi == std::string::npos || semi - i > 12) {
      out += s[i];
      continue;
    }
    const std::string ent = s.substr(i + 1, semi - i - 1);
    if (ent == "amp")
      out += '&';
    else if (ent == "lt")
      out += '<';
    else if (ent == "gt")
      out += '>';
    else if (ent == "quot")
      out += '"';
    else if (ent == "apos")
      out += '\'';
    else if (ent.size() > 1 && ent[0] == '#') {
      const bool hex = ent[1] == 'x' || ent[1] == 'X';
      char* end = nullptr;
      const unsigned long cp = std::strtoul(ent.c_str() + (hex ? 2 : 1), &end, hex ? 16 : 10);
      if (end && *end == '\0') append_utf8(out, cp);
    } else {
      out += s.substr(i, semi - i + 1);
    }
    i = semi;
  }
  return out;
}

class XmlScanner {
 public:
  explicit XmlScanner(const std::string& text) : s_(text) {}

  // Text between the tag just read and the next one, entities decoded, spaces trimmed.
  std::string text() const {
    const auto lt = s_.find('<', pos_);
    return trim(decode_entities(s_.substr(pos_, (lt == std::string::npos ? s_.size() : lt) - pos_)));
  }

  // Next element tag; false at the end. Comments, CDATA, declarations and processing
  // instructions are skipped; text content is ignored.
  bool next(XmlTag& tag) {
    while (true) {
      const auto lt = s_.find('<', pos_);
      if (lt == std::string::npos) return false;
      pos_ = lt;
      if (s_.compare(pos_, 4, "<!--") == 0) {
        if (!skip_past("-->")) return false;
        continue;
      }
      if (s_.compare(pos_, 9, "<![CDATA[") == 0) {
        if (!skip_past("]]>")) return false;
        continue;
      }
      if (s_.compare(pos_, 2, "<?") == 0) {
        if (!skip_past("?>")) return false;
        continue;
      }
      if (s_.compare(pos_, 2, "<!") == 0) {
        if (!skip_past(">")) return false;
        continue;
      }
      return parse_tag(tag);
    }
  }

 private:
  bool skip_past(const char* end) {
    const auto e = s_.find(end, pos_);
    if (e == std::string::npos) {
      pos_ = s_.size();
      return false;
    }
    pos_ = e + std::strlen(end);
    return true;
  }

  static bool name_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == ':' || c == '_' || c == '-' ||
           c == '.' || static_cast<unsigned char>(c) >= 0x80;
  }

  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }

  bool parse_tag(XmlTag& tag) {
    tag = XmlTag{};
    ++pos_;  // '<'
    if (pos_ < s_.size() && s_[pos_] == '/') {
      tag.closing = true;
      ++pos_;
    }
    const std::size_t n0 = pos_;
    while (pos_ < s_.size() && name_char(s_[pos_])) ++pos_;
    tag.name = local_name(s_.substr(n0, pos_ - n0));
    while (pos_ < s_.size()) {
      skip_space();
      if (pos_ >= s_.size()) break;
      const char c = s_[pos_];
      if (c == '>') {
        ++pos_;
        return true;
      }
      if (c == '/') {
        tag.self_closing = true;
        ++pos_;
        continue;
      }
      const std::size_t a0 = pos_;
      while (pos_ < s_.size() && name_char(s_[pos_])) ++pos_;
      if (pos_ == a0) {  // junk: skip one character so the scan always advances
        ++pos_;
        continue;
      }
      std::string key = local_name(s_.substr(a0, pos_ - a0));
      skip_space();
      std::string value;
      if (pos_ < s_.size() && s_[pos_] == '=') {
        ++pos_;
        skip_space();
        if (pos_ < s_.size() && (s_[pos_] == '"' || s_[pos_] == '\'')) {
          const char q = s_[pos_++];
          const auto e = s_.find(q, pos_);
          if (e == std::string::npos) {
            pos_ = s_.size();
            return false;
          }
          value = decode_entities(s_.substr(pos_, e - pos_));
          pos_ = e + 1;
        }
      }
      tag.attrs.emplace_back(std::move(key), std::move(value));
    }
    return false;  // unterminated tag
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

std::int64_t attr_count(const XmlTag& tag, const char* key, std::int64_t fallback,
                        bool* present = nullptr) {
  const std::string* v = tag.attr(key);
  if (present) *present = false;
  if (!v) return fallback;
  std::int64_t n = 0;
  if (!parse_count(*v, n))
    throw Error(std::string("OME-XML: ") + tag.name + " " + key + "=\"" + v->substr(0, 40) +
                "\" is not a valid count");
  if (present) *present = true;
  return n;
}

double attr_real(const XmlTag& tag, const char* key) {
  const std::string* v = tag.attr(key);
  double d = 0.0;
  if (!v || !parse_real(*v, d) || !(d > 0.0)) return 0.0;
  return d;
}

}  // namespace

std::optional<ImageJMeta> parse_imagej_description(const std::string& text) {
  if (text.compare(0, 7, "ImageJ=") != 0) return std::nullopt;
  ImageJMeta m;
  std::size_t pos = 0;
  while (pos < text.size()) {
    auto nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    std::int64_t n = 0;
    if (key == "ImageJ")
      m.version = value;
    else if (key == "images" && parse_count(value, n))
      m.images = n;
    else if (key == "channels" && parse_count(value, n))
      m.channels = n;
    else if (key == "slices" && parse_count(value, n))
      m.slices = n;
    else if (key == "frames" && parse_count(value, n))
      m.frames = n;
    else if (key == "hyperstack")
      m.hyperstack = value == "true";
    else if (key == "unit")
      m.unit = decode_java_escapes(value);
    else if (key == "spacing") {
      double d = 0.0;
      if (parse_real(value, d) && d > 0.0) m.spacing = d;
    }
    // ImageJ stores its "Info" property as a multi-line value after "Info=" only in its
    // own tag (50839), so the description has nothing more the reader needs.
  }
  return m;
}

std::optional<OmeMeta> parse_ome_xml(const std::string& text) {
  XmlScanner scan(text);
  XmlTag tag;
  bool seen_ome = false;
  int image_depth = 0;  // inside the first Image element
  bool first_image_done = false;
  bool in_pixels = false, have_pixels = false, have_channel = false;
  bool in_tiffdata = false;
  OmeMeta m;
  while (scan.next(tag)) {
    if (tag.name == "OME" && !tag.closing && !seen_ome) {
      seen_ome = true;
      if (const auto* v = tag.attr("UUID")) m.root_uuid = trim(*v);
    }
    if (!seen_ome) continue;
    if (tag.name == "Image") {
      if (!tag.closing) {
        ++m.image_count;
        if (!first_image_done && !tag.self_closing) image_depth = 1;
      } else if (image_depth) {
        image_depth = 0;
        first_image_done = true;
      }
      continue;
    }
    if (!image_depth) continue;
    if (tag.name == "Pixels") {
      if (tag.closing) {
        in_pixels = false;
        continue;
      }
      if (have_pixels) continue;
      have_pixels = true;
      in_pixels = !tag.self_closing;
      m.size_x = attr_count(tag, "SizeX", 0);
      m.size_y = attr_count(tag, "SizeY", 0);
      m.size_z = attr_count(tag, "SizeZ", 1);
      m.size_c = attr_count(tag, "SizeC", 1);
      m.size_t = attr_count(tag, "SizeT", 1);
      if (const auto* v = tag.attr("DimensionOrder")) m.dimension_order = *v;
      if (const auto* v = tag.attr("Type")) m.type = *v;
      m.physical_x = attr_real(tag, "PhysicalSizeX");
      m.physical_y = attr_real(tag, "PhysicalSizeY");
      m.physical_z = attr_real(tag, "PhysicalSizeZ");
      if (const auto* v = tag.attr("PhysicalSizeXUnit")) m.unit_x = *v;
      if (const auto* v = tag.attr("PhysicalSizeYUnit")) m.unit_y = *v;
      if (const auto* v = tag.attr("PhysicalSizeZUnit")) m.unit_z = *v;
      continue;
    }
    if (!in_pixels) continue;
    if (tag.name == "Channel" && !tag.closing && !have_channel) {
      have_channel = true;
      m.samples_per_pixel = std::max<std::int64_t>(1, attr_count(tag, "SamplesPerPixel", 1));
    } else if (tag.name == "TiffData") {
      if (tag.closing) {
        in_tiffdata = false;
        continue;
      }
      OmeTiffData td;
      td.ifd = attr_count(tag, "IFD", 0, &td.has_ifd);
      td.first_z = attr_count(tag, "FirstZ", 0);
      td.first_c = attr_count(tag, "FirstC", 0);
      td.first_t = attr_count(tag, "FirstT", 0);
      td.plane_count = attr_count(tag, "PlaneCount", 0, &td.has_plane_count);
      m.tiff_data.push_back(td);
      in_tiffdata = !tag.self_closing;
    } else if (tag.name == "UUID" && !tag.closing && in_tiffdata && !m.tiff_data.empty()) {
      if (const auto* v = tag.attr("FileName")) m.tiff_data.back().file_name = *v;
      if (!tag.self_closing) m.tiff_data.back().uuid = scan.text();
    }
  }
  if (!seen_ome) return std::nullopt;
  if (!have_pixels) throw Error("OME-XML has no Pixels element");
  if (m.size_x <= 0 || m.size_y <= 0 || m.size_z <= 0 || m.size_c <= 0 || m.size_t <= 0)
    throw Error("OME-XML Pixels has an empty size (SizeX=" + std::to_string(m.size_x) +
                " SizeY=" + std::to_string(m.size_y) + " SizeZ=" + std::to_string(m.size_z) +
                " SizeC=" + std::to_string(m.size_c) + " SizeT=" + std::to_string(m.size_t) + ")");
  return m;
}

OmePlaneMap build_ome_plane_map(const OmeMeta& meta, std::int64_t channels_in_pages,
                                const std::string& this_file) {
  const std::string& order = meta.dimension_order;
  if (order.size() != 5 || order.compare(0, 2, "XY") != 0 || order.find('Z') == std::string::npos ||
      order.find('C') == std::string::npos || order.find('T') == std::string::npos)
    throw Error("OME-XML DimensionOrder \"" + order.substr(0, 16) + "\" is not valid");
  OmePlaneMap map;
  map.size_z = meta.size_z;
  map.size_c = channels_in_pages;
  map.size_t = meta.size_t;
  const std::int64_t planes_max = kMaxCount;
  if (map.size_z > planes_max / map.size_c || map.size_z * map.size_c > planes_max / map.size_t)
    throw Error("OME-XML plane count overflows");
  const std::int64_t planes = map.size_z * map.size_c * map.size_t;
  if (planes > (std::int64_t(1) << 26))
    throw Error("OME-XML declares " + std::to_string(planes) + " planes (more than supported)");
  map.ifd.assign(std::size_t(planes), -1);

  // Position of a plane in IFD order: the DimensionOrder letters after XY, fastest first.
  auto n_of = [&](char d) { return d == 'Z' ? map.size_z : d == 'C' ? map.size_c : map.size_t; };
  const char d0 = order[2], d1 = order[3], d2 = order[4];
  auto to_zct = [&](std::int64_t p, std::int64_t& z, std::int64_t& c, std::int64_t& t) {
    std::int64_t idx[3];
    idx[0] = p % n_of(d0);
    p /= n_of(d0);
    idx[1] = p % n_of(d1);
    idx[2] = p / n_of(d1);
    const char dims[3] = {d0, d1, d2};
    for (int k = 0; k < 3; ++k) {
      if (dims[k] == 'Z')
        z = idx[k];
      else if (dims[k] == 'C')
        c = idx[k];
      else
        t = idx[k];
    }
  };
  auto from_zct = [&](std::int64_t z, std::int64_t c, std::int64_t t) {
    auto v = [&](char d) { return d == 'Z' ? z : d == 'C' ? c : t; };
    return v(d0) + n_of(d0) * (v(d1) + n_of(d1) * v(d2));
  };
  // The root UUID identifies this file whatever it is called now; a FileName is only
  // compared when there are no UUIDs to compare.
  auto in_this_file = [&](const OmeTiffData& td) {
    if (!td.uuid.empty() && !meta.root_uuid.empty()) return td.uuid == meta.root_uuid;
    return td.file_name.empty() || td.file_name == this_file;
  };
  auto store = [&](std::int64_t order_pos, std::int64_t ifd, const OmeTiffData* td) {
    std::int64_t z = 0, c = 0, t = 0;
    to_zct(order_pos, z, c, t);
    const std::size_t i = map.index(z, c, t);
    map.ifd[i] = ifd;
    if (td && !in_this_file(*td)) {
      if (map.other_file.empty()) {
        map.other_file.resize(map.ifd.size());
        map.other_uuid.resize(map.ifd.size());
      }
      map.other_file[i] = td->file_name;
      map.other_uuid[i] = td->uuid;
    }
  };

  if (meta.tiff_data.empty()) {
    for (std::int64_t p = 0; p < planes; ++p) store(p, p, nullptr);
    return map;
  }
  for (const OmeTiffData& td : meta.tiff_data) {
    if (td.first_z >= map.size_z || td.first_c >= map.size_c || td.first_t >= map.size_t)
      continue;  // outside the declared sizes: ignored, the plane stays unmapped
    const std::int64_t start = from_zct(td.first_z, td.first_c, td.first_t);
    std::int64_t count = td.has_plane_count ? td.plane_count : (td.has_ifd ? 1 : planes - start);
    count = std::min(count, planes - start);
    for (std::int64_t k = 0; k < count; ++k) store(start + k, td.ifd + k, &td);
  }
  return map;
}

std::optional<double> micron_per_unit(const std::string& unit_in) {
  std::string u = trim(unit_in);
  // Latin-1 micro sign (0xB5) as well as UTF-8 "µ" (C2 B5) and Greek mu (CE BC).
  std::string norm;
  for (std::size_t i = 0; i < u.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(u[i]);
    if (c == 0xC2 && i + 1 < u.size() && static_cast<unsigned char>(u[i + 1]) == 0xB5) {
      norm += 'u';
      ++i;
    } else if (c == 0xCE && i + 1 < u.size() && static_cast<unsigned char>(u[i + 1]) == 0xBC) {
      norm += 'u';
      ++i;
    } else if (c == 0xB5) {
      norm += 'u';
    } else {
      norm += char(std::tolower(c));
    }
  }
  struct Entry {
    const char* name;
    double micron;
  };
  static const Entry table[] = {
      {"um", 1.0},          {"micron", 1.0},      {"microns", 1.0},     {"micrometer", 1.0},
      {"micrometers", 1.0}, {"micrometre", 1.0},  {"micrometres", 1.0}, {"nm", 1e-3},
      {"nanometer", 1e-3},  {"nanometers", 1e-3}, {"nanometre", 1e-3},  {"mm", 1e3},
      {"millimeter", 1e3},  {"millimeters", 1e3}, {"cm", 1e4},          {"centimeter", 1e4},
      {"m", 1e6},           {"meter", 1e6},       {"metre", 1e6},       {"pm", 1e-6},
      {"a", 1e-4},          {"angstrom", 1e-4},   {"in", 25400.0},      {"inch", 25400.0},
  };
  for (const Entry& e : table)
    if (norm == e.name) return e.micron;
  // "Å" in UTF-8 (C3 85) or as the angstrom sign (E2 84 AB).
  if (u == "\xC3\x85" || u == "\xE2\x84\xAB") return 1e-4;
  return std::nullopt;
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i]));
    const bool db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t i0 = i, j0 = j;
      while (i0 < a.size() && a[i0] == '0') ++i0;
      while (j0 < b.size() && b[j0] == '0') ++j0;
      std::size_t i1 = i0, j1 = j0;
      while (i1 < a.size() && std::isdigit(static_cast<unsigned char>(a[i1]))) ++i1;
      while (j1 < b.size() && std::isdigit(static_cast<unsigned char>(b[j1]))) ++j1;
      const std::size_t la = i1 - i0, lb = j1 - j0;
      if (la != lb) return la < lb;
      const int c = a.compare(i0, la, b, j0, lb);
      if (c != 0) return c < 0;
      i = i1;
      j = j1;
      continue;
    }
    const int ca = std::tolower(static_cast<unsigned char>(a[i]));
    const int cb = std::tolower(static_cast<unsigned char>(b[j]));
    if (ca != cb) return ca < cb;
    ++i;
    ++j;
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;
}

}  // namespace lfc::io::detail
