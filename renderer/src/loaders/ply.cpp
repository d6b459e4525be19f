//===- ply.cpp - Stanford PLY meshes, ASCII and binary -------------------===//
//
// Written by hand because Debian packages no C or C++ PLY library (no rply,
// happly, tinyply or miniply; its python3-rply is an unrelated parser
// generator). The file is mapped (or read) whole; binary element data
// is decoded in place: fixed-size records in cache-sized blocks, one tight
// loop per wanted property and type; records with lists one by one, and
// triangle-only face lists by a loop of their own. ASCII data is first converted to the same binary
// records (native byte order), remembering each record's line for messages, and then takes the
// binary path.
//
// Matched to Mitsuba 3's `ply` plugin (src/shapes/ply.cpp, ply.h, v3.x):
//  - Header: `ply`, then `format ascii|binary_little_endian|
//    binary_big_endian 1.0`, `element`, `property [list <count> <item>]`,
//    `comment`, `end_header`; the types char uchar short ushort int uint
//    float double, and Mitsuba's extra names int8 uint8 int16 uint16 int32
//    uint32 long ulong half float16 float32 float64. We also accept
//    `obj_info` lines, which Mitsuba rejects.
//  - Vertex properties: x y z; nx ny nz (all three, else no normals); UVs
//    from u v, else texture_u texture_v, else s t; colours from r g b, else
//    red green blue. UVs are the file's (Mitsuba's `flip_tex_coords`
//    defaults to false for PLY; the plugin applies it). Normals are
//    normalized (zero stays zero).
//  - Colours of an integer type are divided by the type's maximum and then
//    decoded from sRGB to linear, as Mitsuba's struct converter does for
//    integer fields (flags Normalized | Gamma); float colours are taken as
//    they are.
//  - Faces: the list `vertex_index`, else `vertex_indices`, of any integer
//    count and item type. Mitsuba accepts triangles only; we also
//    triangulate polygons as fans (c0, c1, c2), (c0, c2, c3), ..., and a
//    face of fewer than three corners makes no triangle. Degenerate
//    triangles are kept.
//  - Further vertex and face properties become mesh attributes (the
//    `mesh_attribute` texture) as Mitsuba groups them: face colours
//    (r g b, red green blue) are "face_color", decoded as vertex colours
//    are; consecutive {prefix}_{x y z | r g b | 0 1 2 | 1 2 3} make
//    "vertex_<prefix>" / "face_<prefix>" of 3 components ("_color"
//    appended for r g b), a lone {prefix}_x one of 1; a polygon's face
//    values go to each triangle of its fan.
//  - Other properties (lists included) and other elements are skipped.
//    Content after the last element is an error, as in Mitsuba (trailing
//    white space is allowed in ASCII files).
//  - Non-finite positions are errors, as in Mitsuba; non-finite normals too.
// Where we differ: integer positions, normals and UVs are taken as their
// values (Mitsuba would normalize them like colours, which no file relies
// on), and an index past the vertex count is an error (Mitsuba 3.9 does not
// check it).
//
//===----------------------------------------------------------------------===//

#include "mesh_io_common.h"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <new>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace luisa::render {

namespace {

using mesh_io::fail;

enum class PlyType : uint8_t {
  Int8,
  UInt8,
  Int16,
  UInt16,
  Int32,
  UInt32,
  Int64,
  UInt64,
  Float16,
  Float32,
  Float64
};

struct PlyTypeName {
  std::string_view name;
  PlyType type;
};
// PLY's type names, then the extra ones Mitsuba's ply.h accepts.
// clang-format off
constexpr PlyTypeName ply_type_names[] = {
    {"char", PlyType::Int8},       {"uchar", PlyType::UInt8},
    {"short", PlyType::Int16},     {"ushort", PlyType::UInt16},
    {"int", PlyType::Int32},       {"uint", PlyType::UInt32},
    {"float", PlyType::Float32},   {"double", PlyType::Float64},
    {"int8", PlyType::Int8},       {"uint8", PlyType::UInt8},
    {"int16", PlyType::Int16},     {"uint16", PlyType::UInt16},
    {"int32", PlyType::Int32},     {"uint32", PlyType::UInt32},
    {"long", PlyType::Int64},      {"ulong", PlyType::UInt64},
    {"half", PlyType::Float16},    {"float16", PlyType::Float16},
    {"float32", PlyType::Float32}, {"float64", PlyType::Float64},
};
// clang-format on

size_t type_size(PlyType t) noexcept {
  switch (t) {
  case PlyType::Int8:
  case PlyType::UInt8: return 1;
  case PlyType::Int16:
  case PlyType::UInt16:
  case PlyType::Float16: return 2;
  case PlyType::Int32:
  case PlyType::UInt32:
  case PlyType::Float32: return 4;
  case PlyType::Int64:
  case PlyType::UInt64:
  case PlyType::Float64: return 8;
  }
  return 1;
}
bool is_integer(PlyType t) noexcept {
  return t != PlyType::Float16 && t != PlyType::Float32 && t != PlyType::Float64;
}
/// The largest value of an integer type, which Mitsuba normalizes by.
double type_max(PlyType t) noexcept {
  switch (t) {
  case PlyType::Int8: return 127.0;
  case PlyType::UInt8: return 255.0;
  case PlyType::Int16: return 32767.0;
  case PlyType::UInt16: return 65535.0;
  case PlyType::Int32: return 2147483647.0;
  case PlyType::UInt32: return 4294967295.0;
  case PlyType::Int64: return 9223372036854775807.0;
  case PlyType::UInt64: return 18446744073709551615.0;
  default: return 1.0;
  }
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32; // of the value, or of a list's items
  bool list = false;
  PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;

  [[nodiscard]] bool has_lists() const noexcept {
    for (const PlyProperty &p : properties)
      if (p.list)
        return true;
    return false;
  }
  /// Bytes of a record without lists, or the least a record with lists takes.
  [[nodiscard]] size_t min_record_size() const noexcept {
    size_t size = 0;
    for (const PlyProperty &p : properties)
      size += type_size(p.list ? p.count_type : p.type);
    return size;
  }
  [[nodiscard]] int find(std::string_view name) const noexcept {
    for (size_t i = 0; i < properties.size(); ++i)
      if (properties[i].name == name)
        return int(i);
    return -1;
  }
};

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  size_t data_offset = 0; // first byte after the end_header line
  size_t lines = 0;       // lines the header spans
};

std::string line_at(size_t line) { return "line " + std::to_string(line); }

std::vector<std::string_view> split_blanks(std::string_view s) {
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t'))
      ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t')
      ++j;
    if (j > i)
      tokens.push_back(s.substr(i, j - i));
    i = j;
  }
  return tokens;
}

PlyHeader parse_header(const std::filesystem::path &path, const mesh_io::FileBytes &file) {
  PlyHeader header;
  const char *p = file.begin(), *end = file.end();
  bool format_seen = false;
  size_t line = 0;
  auto error = [&](std::string_view what) { fail(path, line_at(line), what); };
  auto parse_type = [&](std::string_view name) {
    for (const PlyTypeName &t : ply_type_names)
      if (t.name == name)
        return t.type;
    error("unknown property type '" + std::string(name) + "'");
    return PlyType::UInt8; // not reached: error() throws
  };
  for (;;) {
    if (p >= end) {
      if (line == 0)
        fail(path, "", "the file is empty (not a PLY file)");
      fail(path, line_at(line), "the header ends without 'end_header'");
    }
    ++line;
    const char *eol = static_cast<const char *>(std::memchr(p, '\n', size_t(end - p)));
    const char *next = eol ? eol + 1 : end;
    std::string_view text(p, size_t((eol ? eol : end) - p));
    if (!text.empty() && text.back() == '\r')
      text.remove_suffix(1);
    p = next;
    if (line == 1) {
      if (text != "ply")
        fail(path, line_at(1), "not a PLY file (the first line is not 'ply')");
      continue;
    }
    auto tokens = split_blanks(text);
    if (tokens.empty())
      continue;
    std::string_view keyword = tokens[0];
    if (keyword == "comment" || keyword == "obj_info")
      continue;
    if (keyword == "format") {
      if (format_seen)
        error("a second 'format' line");
      if (tokens.size() != 3)
        error("'format' takes a format and the version 1.0");
      if (tokens[1] == "ascii")
        header.format = PlyFormat::Ascii;
      else if (tokens[1] == "binary_little_endian")
        header.format = PlyFormat::BinaryLittleEndian;
      else if (tokens[1] == "binary_big_endian")
        header.format = PlyFormat::BinaryBigEndian;
      else
        error("unknown format '" + std::string(tokens[1]) + "'");
      if (tokens[2] != "1.0")
        error("unknown PLY version '" + std::string(tokens[2]) + "'");
      format_seen = true;
    } else if (keyword == "element") {
      if (tokens.size() != 3)
        error("'element' takes a name and a count");
      PlyElement element;
      element.name = std::string(tokens[1]);
      std::string_view count = tokens[2];
      auto [ptr, ec] = std::from_chars(count.data(), count.data() + count.size(), element.count);
      if (ec != std::errc() || ptr != count.data() + count.size())
        error("element count '" + std::string(count) + "' is not a non-negative integer");
      for (const PlyElement &e : header.elements)
        if (e.name == element.name)
          error("a second '" + element.name + "' element");
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (!format_seen)
        error("'property' before 'format'");
      if (header.elements.empty())
        error("'property' before any 'element'");
      PlyProperty property;
      if (tokens.size() >= 2 && tokens[1] == "list") {
        if (tokens.size() != 5)
          error("'property list' takes a count type, an item type and a name");
        property.list = true;
        property.count_type = parse_type(tokens[2]);
        property.type = parse_type(tokens[3]);
        property.name = std::string(tokens[4]);
        if (!is_integer(property.count_type))
          error("the count type of list '" + property.name + "' is not an integer type");
      } else {
        if (tokens.size() != 3)
          error("'property' takes a type and a name");
        property.type = parse_type(tokens[1]);
        property.name = std::string(tokens[2]);
      }
      PlyElement &element = header.elements.back();
      if (element.find(property.name) >= 0)
        error("a second property '" + property.name + "' in element '" + element.name + "'");
      element.properties.push_back(std::move(property));
    } else if (keyword == "end_header") {
      if (tokens.size() != 1)
        error("text after 'end_header'");
      if (!format_seen)
        error("the header has no 'format' line");
      break;
    } else {
      error("unknown header keyword '" + std::string(keyword) + "'");
    }
  }
  header.data_offset = size_t(p - file.begin());
  header.lines = line;
  return header;
}

// ---- binary values -------------------------------------------------------

template <typename T> T byteswap(T value) noexcept {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T) / 2; ++i)
    std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

struct HalfBits {
  uint16_t bits;
};

template <typename T, bool Swap> auto load(const uint8_t *p) noexcept {
  if constexpr (std::is_same_v<T, HalfBits>) {
    uint16_t bits;
    std::memcpy(&bits, p, 2);
    if constexpr (Swap)
      bits = byteswap(bits);
    return float(std::bit_cast<half>(bits));
  } else {
    T value;
    std::memcpy(&value, p, sizeof(T));
    if constexpr (Swap)
      value = byteswap(value);
    return value;
  }
}

/// Calls f.template operator()<T>() with the C++ type that stores `t`.
template <typename F> decltype(auto) with_type(PlyType t, F &&f) {
  switch (t) {
  case PlyType::Int8: return f.template operator()<int8_t>();
  case PlyType::UInt8: return f.template operator()<uint8_t>();
  case PlyType::Int16: return f.template operator()<int16_t>();
  case PlyType::UInt16: return f.template operator()<uint16_t>();
  case PlyType::Int32: return f.template operator()<int32_t>();
  case PlyType::UInt32: return f.template operator()<uint32_t>();
  case PlyType::Int64: return f.template operator()<int64_t>();
  case PlyType::UInt64: return f.template operator()<uint64_t>();
  case PlyType::Float16: return f.template operator()<HalfBits>();
  case PlyType::Float32: return f.template operator()<float>();
  case PlyType::Float64: return f.template operator()<double>();
  }
  return f.template operator()<uint8_t>();
}

double load_as_double(PlyType t, const uint8_t *p, bool swap) noexcept {
  return with_type(
      t, [&]<typename T>() { return swap ? double(load<T, true>(p)) : double(load<T, false>(p)); });
}

/// An integer value (list counts, vertex indices); false if negative.
bool load_as_index(PlyType t, const uint8_t *p, bool swap, uint64_t &out) noexcept {
  return with_type(t, [&]<typename T>() {
    if constexpr (std::is_integral_v<T>) {
      T v = swap ? load<T, true>(p) : load<T, false>(p);
      if constexpr (std::is_signed_v<T>)
        if (v < 0)
          return false;
      out = uint64_t(v);
      return true;
    } else {
      return false;
    }
  });
}

// ---- the element data, binary or converted from ASCII --------------------

struct PlyData {
  const std::filesystem::path *path = nullptr;
  const uint8_t *bytes = nullptr; // the element records
  size_t size = 0;
  bool swap = false;
  bool ascii = false;
  size_t file_offset = 0; // binary: where bytes[0] lies in the file
  // ASCII: the line of each record, per element.
  std::vector<std::vector<uint32_t>> record_lines;
  std::vector<uint8_t> converted; // ASCII: the records as binary

  std::string where(size_t element_index, const PlyElement &element, uint64_t record,
                    size_t offset) const {
    std::string what = element.name + " " + std::to_string(record);
    if (ascii) {
      const auto &lines = record_lines[element_index];
      size_t line = record < lines.size() ? lines[record] : 0;
      return line_at(line) + " (" + what + ")";
    }
    return "byte offset " + std::to_string(file_offset + offset) + " (" + what + ")";
  }
  [[noreturn]] void truncated(size_t element_index, const PlyElement &element, uint64_t record,
                              size_t offset) const {
    fail(*path, where(element_index, element, record, offset),
         "the data ends inside element '" + element.name + "' (" + std::to_string(element.count) +
             " records declared)");
  }
};

/// ASCII records → binary records in native byte order.
class AsciiConverter {
public:
  AsciiConverter(const std::filesystem::path &path, const char *begin, const char *end,
                 size_t first_line)
      : _path(path), _p(begin), _end(end), _line(first_line) {}

  void convert(const PlyHeader &header, PlyData &data) {
    data.record_lines.resize(header.elements.size());
    for (size_t e = 0; e < header.elements.size(); ++e) {
      const PlyElement &element = header.elements[e];
      if (element.properties.empty())
        continue; // records of no values take no text
      // Every record takes at least one token, so the text bounds the count.
      size_t bound = size_t(_end - _p) / 2 + 1;
      data.record_lines[e].reserve(size_t(std::min<uint64_t>(element.count, bound)));
      for (uint64_t r = 0; r < element.count; ++r) {
        skip_space();
        if (_p == _end)
          fail(_path, line_at(_line),
               "the data ends in element '" + element.name + "' after " + std::to_string(r) +
                   " of " + std::to_string(element.count) + " records");
        if (_line > std::numeric_limits<uint32_t>::max())
          fail(_path, line_at(_line), "too many lines");
        data.record_lines[e].push_back(uint32_t(_line));
        for (const PlyProperty &property : element.properties) {
          if (!property.list) {
            value(property.type, element, property, r);
            continue;
          }
          uint64_t n = count(property.count_type, element, property, r);
          for (uint64_t i = 0; i < n; ++i)
            value(property.type, element, property, r);
        }
      }
    }
    skip_space();
    if (_p != _end)
      fail(_path, line_at(_line), "content after the last element");
    data.converted = std::move(_out);
  }

private:
  void skip_space() {
    while (_p < _end) {
      char c = *_p;
      if (c == '\n')
        ++_line;
      else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v')
        break;
      ++_p;
    }
  }
  std::string_view token(const PlyElement &element, const PlyProperty &property, uint64_t record) {
    skip_space();
    const char *start = _p;
    while (_p < _end && *_p != ' ' && *_p != '\t' && *_p != '\r' && *_p != '\n' && *_p != '\f' &&
           *_p != '\v')
      ++_p;
    if (start == _p)
      fail(_path, line_at(_line),
           "the data ends inside " + element.name + " " + std::to_string(record) + " (property '" +
               property.name + "')");
    return {start, size_t(_p - start)};
  }
  template <typename T> void append(T value) {
    size_t at = _out.size();
    _out.resize(at + sizeof(T));
    std::memcpy(_out.data() + at, &value, sizeof(T));
  }
  [[noreturn]] void bad(std::string_view text, const PlyElement &element,
                        const PlyProperty &property, uint64_t record, const char *why) {
    fail(_path, line_at(_line),
         "'" + std::string(text) + "' " + why + " (property '" + property.name + "' of " +
             element.name + " " + std::to_string(record) + ")");
  }
  uint64_t count(PlyType type, const PlyElement &element, const PlyProperty &property,
                 uint64_t record) {
    std::string_view text = token(element, property, record);
    std::string_view digits = text[0] == '+' ? text.substr(1) : text;
    uint64_t n = 0;
    auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (ec != std::errc() || ptr != digits.data() + digits.size() || digits.empty())
      bad(text, element, property, record, "is not a list length");
    if (double(n) > type_max(type))
      bad(text, element, property, record, "is out of range for the list's count type");
    with_type(type, [&]<typename T>() {
      if constexpr (std::is_integral_v<T>)
        append(T(n));
    });
    return n;
  }
  void value(PlyType type, const PlyElement &element, const PlyProperty &property,
             uint64_t record) {
    std::string_view text = token(element, property, record);
    std::string_view digits = text[0] == '+' ? text.substr(1) : text;
    const char *first = digits.data(), *last = digits.data() + digits.size();
    with_type(type, [&]<typename T>() {
      if constexpr (std::is_integral_v<T>) {
        T v{};
        auto [ptr, ec] = std::from_chars(first, last, v);
        if (ec == std::errc::result_out_of_range)
          bad(text, element, property, record, "is out of the property type's range");
        if (ec != std::errc() || ptr != last || digits.empty())
          bad(text, element, property, record, "is not an integer");
        append(v);
      } else {
        using Parsed = std::conditional_t<std::is_same_v<T, double>, double, float>;
        Parsed v{};
        auto [ptr, ec] = std::from_chars(first, last, v);
        if (ec == std::errc::result_out_of_range)
          bad(text, element, property, record, "is out of the property type's range");
        if (ec != std::errc() || ptr != last || digits.empty())
          bad(text, element, property, record, "is not a number");
        if constexpr (std::is_same_v<T, HalfBits>)
          append(std::bit_cast<uint16_t>(half(v)));
        else
          append(v);
      }
    });
  }

  const std::filesystem::path &_path;
  const char *_p, *_end;
  size_t _line;
  std::vector<uint8_t> _out;
};

// ---- decoding ------------------------------------------------------------

/// Where one float of a vertex attribute goes: base[i * stride].
struct Column {
  int property = -1;
  float *base = nullptr;
  size_t stride = 0;
};

template <typename T, bool Swap>
void extract_column(const uint8_t *src, size_t count, size_t record_size, float *dst,
                    size_t dst_stride) noexcept {
  for (size_t i = 0; i < count; ++i, src += record_size, dst += dst_stride)
    *dst = float(load<T, Swap>(src));
}

class PlyDecoder {
public:
  PlyDecoder(const std::filesystem::path &path, const PlyHeader &header, PlyData &data)
      : _path(path), _header(header), _data(data) {}

  MeshData decode() {
    int vertex_element = -1, face_element = -1;
    for (size_t e = 0; e < _header.elements.size(); ++e) {
      if (_header.elements[e].name == "vertex")
        vertex_element = int(e);
      else if (_header.elements[e].name == "face")
        face_element = int(e);
    }
    if (vertex_element < 0)
      fail(_path, "", "the file has no 'vertex' element");
    if (face_element < 0)
      fail(_path, "", "the mesh is empty (the file has no 'face' element)");
    _vertex_count = _header.elements[vertex_element].count;
    if (_vertex_count > std::numeric_limits<uint32_t>::max())
      fail(_path, "", "more than 2^32 - 1 vertices");

    size_t offset = 0;
    for (size_t e = 0; e < _header.elements.size(); ++e) {
      const PlyElement &element = _header.elements[e];
      if (int(e) == vertex_element)
        offset = decode_vertices(e, element, offset);
      else if (int(e) == face_element)
        offset = decode_faces(e, element, offset);
      else
        offset = skip_element(e, element, offset);
    }
    if (offset != _data.size) {
      if (_data.ascii) // the converter has checked; cannot happen
        fail(_path, "", "content after the last element");
      fail(_path, "byte offset " + std::to_string(_data.file_offset + offset),
           std::to_string(_data.size - offset) + " bytes of content after the last element");
    }
    mesh_io::require_triangles(_path, _mesh);
    return std::move(_mesh);
  }

private:
  /// The byte after a record with lists that starts at `offset`, checking
  /// that it lies within the data.
  size_t walk_record(size_t e, const PlyElement &element, uint64_t record, size_t offset) const {
    for (const PlyProperty &property : element.properties) {
      if (!property.list) {
        size_t size = type_size(property.type);
        if (_data.size - offset < size)
          _data.truncated(e, element, record, offset);
        offset += size;
        continue;
      }
      offset = skip_list(e, element, property, record, offset);
    }
    return offset;
  }
  size_t skip_list(size_t e, const PlyElement &element, const PlyProperty &property,
                   uint64_t record, size_t offset) const {
    size_t count_size = type_size(property.count_type);
    if (_data.size - offset < count_size)
      _data.truncated(e, element, record, offset);
    uint64_t n = 0;
    if (!load_as_index(property.count_type, _data.bytes + offset, _data.swap, n))
      fail(_path, _data.where(e, element, record, offset),
           "list '" + property.name + "' has a negative length");
    offset += count_size;
    size_t item = type_size(property.type);
    if (n > (_data.size - offset) / item)
      _data.truncated(e, element, record, offset);
    return offset + size_t(n) * item;
  }

  size_t skip_element(size_t e, const PlyElement &element, size_t offset) const {
    size_t min_size = element.min_record_size();
    if (min_size == 0)
      return offset;
    if (!element.has_lists()) {
      if (element.count > (_data.size - offset) / min_size)
        _data.truncated(e, element, (_data.size - offset) / min_size, _data.size);
      return offset + size_t(element.count) * min_size;
    }
    for (uint64_t r = 0; r < element.count; ++r)
      offset = walk_record(e, element, r, offset);
    return offset;
  }

  int scalar_property(const PlyElement &element, std::string_view name) const {
    int i = element.find(name);
    if (i >= 0 && element.properties[i].list)
      fail(_path, "",
           "property '" + std::string(name) + "' of element '" + element.name + "' is a list");
    return i;
  }
  /// The first of the name pairs/triples the element has all of.
  template <size_t N>
  bool find_all(const PlyElement &element, std::initializer_list<std::array<const char *, N>> names,
                std::array<int, N> &found) const {
    for (const auto &set : names) {
      bool all = true;
      for (size_t i = 0; i < N; ++i)
        all &= element.find(set[i]) >= 0;
      if (all) {
        for (size_t i = 0; i < N; ++i)
          found[i] = scalar_property(element, set[i]);
        return true;
      }
    }
    return false;
  }

  /// Mitsuba's grouping of the further properties of an element into
  /// attributes (ply.h, find_other_fields): consecutive scalar properties
  /// {prefix}_{x,y,z}, _{r,g,b}, _{0,1,2} or _{1,2,3} (or just the first of
  /// them) make "<kind>_<prefix>" of 3 (or 1) components, "_color" appended
  /// for r, g, b; other properties are skipped, as are a prefix seen before,
  /// a broken sequence and a group of 2 or 4.
  struct AttributePlan {
    std::string name;
    std::vector<int> properties;
    bool color = false; // integer values are normalized and sRGB-decoded
  };
  std::vector<AttributePlan> plan_attributes(const PlyElement &element, const std::string &kind,
                                             const std::vector<std::string> &reserved) const {
    std::vector<AttributePlan> plans;
    static constexpr const char *postfixes[4] = {"xr01", "yg12", "zb23", "wa34"};
    std::vector<std::string> seen;
    std::string prefix;
    int category = -1;
    std::vector<int> group;
    auto flush = [&] {
      if (category >= 0 && (group.size() == 1 || group.size() == 3)) {
        plans.push_back({kind + prefix + (category == 1 ? "_color" : ""), group, false});
        seen.push_back(prefix);
      }
      category = -1;
      group.clear();
    };
    for (size_t k = 0; k < element.properties.size(); ++k) {
      const PlyProperty &property = element.properties[k];
      if (property.list || std::find(reserved.begin(), reserved.end(), property.name) != reserved.end())
        continue;
      size_t at = property.name.find_last_of('_');
      if (at == std::string::npos || property.name.size() - at != 2) {
        flush();
        continue;
      }
      std::string p = property.name.substr(0, at);
      char postfix = property.name.back();
      if (category >= 0 && p != prefix)
        flush();
      if (category < 0) {
        if (std::find(seen.begin(), seen.end(), p) != seen.end())
          continue;
        const char *first = std::strchr(postfixes[0], postfix);
        if (!first || postfix == '\0')
          continue;
        category = int(first - postfixes[0]);
        prefix = p;
      } else if (group.size() >= 4 || postfix != postfixes[group.size()][category]) {
        // A broken sequence: the attribute is dropped.
        seen.push_back(prefix);
        category = -1;
        group.clear();
        continue;
      }
      group.push_back(int(k));
    }
    flush();
    return plans;
  }

  size_t decode_vertices(size_t e, const PlyElement &element, size_t offset) {
    std::array<int, 3> position{}, normal{}, color{};
    std::array<int, 2> uv{};
    if (!find_all<3>(element, {{"x", "y", "z"}}, position))
      fail(_path, "", "element 'vertex' lacks one of the properties x, y, z");
    bool has_normals = find_all<3>(element, {{"nx", "ny", "nz"}}, normal);
    bool has_uvs = find_all<2>(element, {{"u", "v"}, {"texture_u", "texture_v"}, {"s", "t"}}, uv);
    bool has_colors = find_all<3>(element, {{"r", "g", "b"}, {"red", "green", "blue"}}, color);

    const size_t count = size_t(_vertex_count);
    size_t min_size = element.min_record_size();
    if (count > (_data.size - offset) / min_size)
      _data.truncated(e, element, (_data.size - offset) / min_size, _data.size);

    if (count == 0)
      return offset; // no records, no bytes; the faces will find no vertex
    _mesh.positions.resize(count);
    if (has_normals)
      _mesh.normals.resize(count);
    if (has_uvs)
      _mesh.uvs.resize(count);
    if (has_colors)
      _mesh.colors.resize(count);
    std::vector<Column> columns;
    auto add = [&](int property, auto &vec, size_t component) {
      using V = typename std::remove_reference_t<decltype(vec)>::value_type;
      columns.push_back({property, &vec.data()->x + component, sizeof(V) / sizeof(float)});
    };
    for (size_t c = 0; c < 3; ++c)
      add(position[c], _mesh.positions, c);
    if (has_normals)
      for (size_t c = 0; c < 3; ++c)
        add(normal[c], _mesh.normals, c);
    if (has_uvs)
      for (size_t c = 0; c < 2; ++c)
        add(uv[c], _mesh.uvs, c);
    if (has_colors)
      for (size_t c = 0; c < 3; ++c)
        add(color[c], _mesh.colors, c);
    const std::vector<std::string> reserved = {
        "x", "y", "z", "nx", "ny", "nz", "u", "v", "texture_u", "texture_v", "s", "t",
        "r", "g", "b", "a", "red", "green", "blue", "alpha"};
    for (const AttributePlan &plan : plan_attributes(element, "vertex_", reserved)) {
      MeshAttribute &a = _mesh.attributes.emplace_back();
      a.name = plan.name;
      a.dimension = uint32_t(plan.properties.size());
      a.values.resize(count * a.dimension);
      for (size_t c = 0; c < plan.properties.size(); ++c)
        columns.push_back({plan.properties[c], a.values.data() + c, a.dimension});
    }

    // Record offsets, kept only where lists make them vary, for messages.
    std::vector<size_t> record_offsets;
    size_t end = offset;
    if (!element.has_lists()) {
      // One tight loop per wanted property, over all records.
      std::vector<size_t> property_offset(element.properties.size());
      size_t at = 0;
      for (size_t k = 0; k < element.properties.size(); ++k) {
        property_offset[k] = at;
        at += type_size(element.properties[k].type);
      }
      // In blocks that stay in cache while each column is taken from them.
      constexpr size_t block = 2048;
      const uint8_t *records = _data.bytes + offset;
      for (size_t first = 0; first < count; first += block) {
        size_t n = std::min(block, count - first);
        for (const Column &column : columns) {
          const uint8_t *src = records + first * min_size + property_offset[column.property];
          float *dst = column.base + first * column.stride;
          with_type(element.properties[column.property].type, [&]<typename T>() {
            if (_data.swap)
              extract_column<T, true>(src, n, min_size, dst, column.stride);
            else
              extract_column<T, false>(src, n, min_size, dst, column.stride);
          });
        }
      }
      end = offset + count * min_size;
    } else {
      record_offsets.resize(count);
      std::vector<size_t> property_at(element.properties.size());
      for (size_t r = 0; r < count; ++r) {
        record_offsets[r] = end;
        for (size_t k = 0; k < element.properties.size(); ++k) {
          const PlyProperty &property = element.properties[k];
          property_at[k] = end;
          if (property.list) {
            end = skip_list(e, element, property, r, end);
          } else {
            if (_data.size - end < type_size(property.type))
              _data.truncated(e, element, r, end);
            end += type_size(property.type);
          }
        }
        for (const Column &column : columns)
          column.base[r * column.stride] =
              float(load_as_double(element.properties[column.property].type,
                                   _data.bytes + property_at[column.property], _data.swap));
      }
    }
    auto record_offset = [&](size_t r) {
      return record_offsets.empty() ? offset + r * min_size : record_offsets[r];
    };

    for (size_t r = 0; r < count; ++r)
      if (!mesh_io::is_finite(_mesh.positions[r]))
        fail(_path, _data.where(e, element, r, record_offset(r)), "the position is not finite");
    if (has_normals)
      for (size_t r = 0; r < count; ++r) {
        if (!mesh_io::is_finite(_mesh.normals[r]))
          fail(_path, _data.where(e, element, r, record_offset(r)), "the normal is not finite");
        _mesh.normals[r] = normalize(_mesh.normals[r]);
      }
    if (has_colors)
      for (size_t c = 0; c < 3; ++c) {
        PlyType type = element.properties[color[c]].type;
        if (!is_integer(type))
          continue;
        float scale = float(1.0 / type_max(type));
        for (float3 &rgb : _mesh.colors)
          rgb[c] = mesh_io::srgb_to_linear(rgb[c] * scale);
      }
    return end;
  }

  template <typename I, bool Swap>
  size_t decode_faces_as(size_t e, const PlyElement &element, size_t list_property, size_t offset) {
    const PlyProperty &indices = element.properties[list_property];
    const size_t count_size = type_size(indices.count_type);
    auto out_of_range = [&](uint64_t f, size_t record, I raw) {
      fail(_path, _data.where(e, element, f, record),
           "vertex index " + std::to_string(raw) + " is out of range (the file has " +
               std::to_string(_vertex_count) + " vertices)");
    };
    auto valid = [&](I raw) {
      if constexpr (std::is_signed_v<I>)
        if (raw < 0)
          return false;
      return uint64_t(raw) < _vertex_count;
    };
    uint64_t f = 0;
    // Face attributes: which property feeds which attribute component.
    std::vector<std::pair<size_t, size_t>> feeds(element.properties.size(), {~size_t(0), 0});
    for (size_t a = 0; a < _face_plans.size(); ++a)
      for (size_t c = 0; c < _face_plans[a].properties.size(); ++c)
        feeds[size_t(_face_plans[a].properties[c])] = {a, c};
    std::vector<float> face_values(element.properties.size(), 0.f);
    if (element.properties.size() == 1) {
      // The common layout: nothing but the list, mostly triangles.
      for (; f < element.count; ++f) {
        if (_data.size - offset < count_size + 3 * sizeof(I))
          break;
        uint64_t n = 0;
        if (!load_as_index(indices.count_type, _data.bytes + offset, Swap, n) || n != 3)
          break;
        const uint8_t *p = _data.bytes + offset + count_size;
        I a = load<I, Swap>(p), b = load<I, Swap>(p + sizeof(I)),
          c = load<I, Swap>(p + 2 * sizeof(I));
        if (!valid(a) || !valid(b) || !valid(c))
          out_of_range(f, offset, !valid(a) ? a : !valid(b) ? b : c);
        _mesh.triangles.push_back({uint32_t(a), uint32_t(b), uint32_t(c)});
        offset += count_size + 3 * sizeof(I);
      }
    }
    // Any record, from the first the loop above did not take.
    for (; f < element.count; ++f) {
      const size_t record = offset;
      for (size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty &property = element.properties[k];
        if (k != list_property) {
          if (property.list) {
            offset = skip_list(e, element, property, f, offset);
          } else {
            if (_data.size - offset < type_size(property.type))
              _data.truncated(e, element, f, offset);
            if (feeds[k].first != ~size_t(0))
              face_values[k] = float(load_as_double(property.type, _data.bytes + offset, Swap));
            offset += type_size(property.type);
          }
          continue;
        }
        if (_data.size - offset < count_size)
          _data.truncated(e, element, f, record);
        uint64_t n = 0;
        if (!load_as_index(indices.count_type, _data.bytes + offset, Swap, n))
          fail(_path, _data.where(e, element, f, record),
               "list '" + indices.name + "' has a negative length");
        offset += count_size;
        if (n > (_data.size - offset) / sizeof(I))
          _data.truncated(e, element, f, record);
        const uint8_t *p = _data.bytes + offset;
        uint32_t first = 0, previous = 0;
        for (uint64_t j = 0; j < n; ++j, p += sizeof(I)) {
          I raw = load<I, Swap>(p);
          if (!valid(raw))
            out_of_range(f, record, raw);
          uint32_t index = uint32_t(raw);
          if (j == 0)
            first = index;
          else if (j >= 2)
            _mesh.triangles.push_back({first, previous, index});
          previous = index;
        }
        offset += size_t(n) * sizeof(I);
      }
      // The face's attribute values, once per triangle of its fan.
      if (!_face_plans.empty()) {
        size_t made = _mesh.triangles.size() - _face_attribute_triangles;
        for (size_t a = 0; a < _face_plans.size(); ++a) {
          MeshAttribute &attribute = _mesh.attributes[_face_attribute_first + a];
          for (size_t t = 0; t < made; ++t)
            for (int property : _face_plans[a].properties)
              attribute.values.push_back(face_values[size_t(property)]);
        }
        _face_attribute_triangles = _mesh.triangles.size();
      }
    }
    return offset;
  }

  size_t decode_faces(size_t e, const PlyElement &element, size_t offset) {
    int list = element.find("vertex_index");
    if (list < 0)
      list = element.find("vertex_indices");
    if (list < 0)
      fail(_path, "", "element 'face' has no list 'vertex_index' or 'vertex_indices'");
    const PlyProperty &indices = element.properties[list];
    if (!indices.list)
      fail(_path, "", "property '" + indices.name + "' of element 'face' is not a list");
    if (!is_integer(indices.type))
      fail(_path, "", "list '" + indices.name + "' does not hold an integer type");
    size_t min_size = element.min_record_size();
    if (element.count > (_data.size - offset) / min_size)
      _data.truncated(e, element, (_data.size - offset) / min_size, _data.size);
    _mesh.triangles.reserve(size_t(element.count));
    // Face colours (r, g, b or red, green, blue) and Mitsuba's other
    // attribute groups.
    _face_plans.clear();
    std::array<int, 3> color{};
    if (find_all<3>(element, {{"r", "g", "b"}, {"red", "green", "blue"}}, color))
      _face_plans.push_back({"face_color", {color[0], color[1], color[2]}, true});
    const std::vector<std::string> reserved = {indices.name, "r", "g", "b", "a", "red", "green",
                                               "blue", "alpha"};
    for (AttributePlan &plan : plan_attributes(element, "face_", reserved))
      _face_plans.push_back(std::move(plan));
    _face_attribute_first = _mesh.attributes.size();
    _face_attribute_triangles = _mesh.triangles.size();
    for (const AttributePlan &plan : _face_plans) {
      MeshAttribute &a = _mesh.attributes.emplace_back();
      a.name = plan.name;
      a.dimension = uint32_t(plan.properties.size());
      a.values.reserve(size_t(element.count) * a.dimension);
    }
    size_t end = with_type(indices.type, [&]<typename I>() -> size_t {
      if constexpr (std::is_integral_v<I>) {
        return _data.swap ? decode_faces_as<I, true>(e, element, size_t(list), offset)
                          : decode_faces_as<I, false>(e, element, size_t(list), offset);
      } else {
        return offset; // excluded above
      }
    });
    // Integer colours as the vertex colours: normalized, then sRGB-decoded.
    for (size_t a = 0; a < _face_plans.size(); ++a) {
      if (!_face_plans[a].color)
        continue;
      MeshAttribute &attribute = _mesh.attributes[_face_attribute_first + a];
      for (size_t c = 0; c < 3; ++c) {
        PlyType type = element.properties[size_t(_face_plans[a].properties[c])].type;
        if (!is_integer(type))
          continue;
        float scale = float(1.0 / type_max(type));
        for (size_t i = c; i < attribute.values.size(); i += 3)
          attribute.values[i] = mesh_io::srgb_to_linear(attribute.values[i] * scale);
      }
    }
    return end;
  }

  const std::filesystem::path &_path;
  const PlyHeader &_header;
  PlyData &_data;
  uint64_t _vertex_count = 0;
  MeshData _mesh;
  /// The face element's attributes (decode_faces), the first of them in
  /// _mesh.attributes, and the triangles made before the current face.
  std::vector<AttributePlan> _face_plans;
  size_t _face_attribute_first = 0, _face_attribute_triangles = 0;
};

} // namespace

MeshData load_ply(const std::filesystem::path &path) {
  try {
    mesh_io::FileBytes file = mesh_io::read_file(path);
    PlyHeader header = parse_header(path, file);
    PlyData data;
    data.path = &path;
    if (header.format == PlyFormat::Ascii) {
      AsciiConverter converter(path, file.begin() + header.data_offset, file.end(),
                               header.lines + 1);
      converter.convert(header, data);
      file.release();
      data.ascii = true;
      data.bytes = data.converted.data();
      data.size = data.converted.size();
    } else {
      data.bytes = reinterpret_cast<const uint8_t *>(file.begin()) + header.data_offset;
      data.size = file.size() - header.data_offset;
      data.file_offset = header.data_offset;
      bool little = header.format == PlyFormat::BinaryLittleEndian;
      data.swap = little != (std::endian::native == std::endian::little);
    }
    return PlyDecoder(path, header, data).decode();
  } catch (const std::bad_alloc &) {
    fail(path, "", "out of memory");
  }
}

} // namespace luisa::render
