// dexsynth's own PLY reader. assimp 5.2.5's PLY importer was found by fuzz_mesh_ply to loop for ever on a
// header without end_header, to abort the process in its triangulation, to allocate what any count
// claims, and (three times, never reproduced alone) to write into memory it had freed: PLY is a small
// format, and reading it here takes that importer out of every path.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "dexsynth/core/error.h"
#include "mesh_file_detail.h"

namespace dexsynth::detail {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };
enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  ///< the value's type, or the items' type of a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;  ///< the first byte after the end_header line
};

std::optional<PlyType> parse_type(const std::string& word) {
  if (word == "char" || word == "int8") return PlyType::kInt8;
  if (word == "uchar" || word == "uint8") return PlyType::kUint8;
  if (word == "short" || word == "int16") return PlyType::kInt16;
  if (word == "ushort" || word == "uint16") return PlyType::kUint16;
  if (word == "int" || word == "int32") return PlyType::kInt32;
  if (word == "uint" || word == "uint32") return PlyType::kUint32;
  if (word == "float" || word == "float32") return PlyType::kFloat32;
  if (word == "double" || word == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

int byte_size(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 8;
}

bool is_integral(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

/// The range an integral type holds (as doubles, which hold every int32 and uint32 exactly).
std::pair<double, double> integral_range(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
      return {-128.0, 127.0};
    case PlyType::kUint8:
      return {0.0, 255.0};
    case PlyType::kInt16:
      return {-32768.0, 32767.0};
    case PlyType::kUint16:
      return {0.0, 65535.0};
    case PlyType::kInt32:
      return {-2147483648.0, 2147483647.0};
    default:
      return {0.0, 4294967295.0};
  }
}

/// Up to 32 characters of `text`, with bytes that are not printable written as \xNN, for messages.
std::string printable(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < 32; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char escaped[5];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      out += escaped;
    }
  }
  return text.size() > 32 ? out + "..." : out;
}

/// The fewest bytes one entry of `element` can take in `format`: an element whose count would need more
/// than the file holds is a corrupt header, refused before anything is allocated for it.
std::uint64_t fewest_bytes_per_entry(const PlyElement& element, PlyFormat format) {
  std::uint64_t bytes = 0;
  for (const PlyProperty& property : element.properties)
    bytes +=
        format == PlyFormat::kAscii ? 2 : byte_size(property.is_list ? property.count_type : property.type);
  return format == PlyFormat::kAscii ? std::max<std::uint64_t>(bytes, 2) - 1 : bytes;
}

PlyHeader read_header(const std::string& bytes, const std::string& file) {
  const std::string where = "mesh '" + file + "': ";
  PlyHeader header;
  bool has_format = false;
  std::size_t position = 0;
  for (int line_number = 1; line_number <= 10000 && position < bytes.size(); ++line_number) {
    const std::size_t end = bytes.find('\n', position);
    std::string line = bytes.substr(position, end == std::string::npos ? std::string::npos : end - position);
    position = end == std::string::npos ? bytes.size() : end + 1;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.pop_back();
    if (line_number == 1) {
      require_input(line == "ply", where + "not a PLY file (its first line is not 'ply')");
      continue;
    }
    std::istringstream words(line);
    std::string keyword;
    if (!(words >> keyword) || keyword == "comment" || keyword == "obj_info") continue;
    const std::string at_line =
        where + "the PLY header's line " + std::to_string(line_number) + " ('" + printable(line) + "')";
    if (keyword == "end_header") {
      require_input(has_format, where + "the PLY header has no 'format' line");
      header.body_offset = position;
      const std::uint64_t body_bytes = bytes.size() - position;
      for (const PlyElement& element : header.elements) {
        if (element.properties.empty()) continue;
        const std::uint64_t fewest = fewest_bytes_per_entry(element, header.format);
        require_input(element.count <= body_bytes / fewest,
                      where + "the PLY header's element '" + element.name + "' claims " +
                          std::to_string(element.count) + " entries, more than the file's " +
                          std::to_string(body_bytes) + " bytes can hold (a truncated or corrupt file)");
      }
      return header;
    }
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      require_input(!has_format, at_line + ": a second 'format' line");
      if (format == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (format == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (format == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        throw InputError(at_line + ": format '" + printable(format) +
                         "' is not ascii, binary_little_endian or binary_big_endian");
      }
      has_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      std::string count_text;
      words >> element.name >> count_text;
      const bool digits = !count_text.empty() && count_text.size() <= 19 &&
                          count_text.find_first_not_of("0123456789") == std::string::npos;
      require_input(digits, where + "the PLY header's element '" + printable(element.name) + "' has count '" +
                                printable(count_text) + "' (not a count this reader takes)");
      element.count = std::stoull(count_text);
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      require_input(!header.elements.empty(), at_line + ": a property before any element");
      PlyProperty property;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type;
        words >> count_type >> type;
        const std::optional<PlyType> parsed = parse_type(count_type);
        require_input(parsed && is_integral(*parsed), at_line + ": a list's count type '" +
                                                          printable(count_type) + "' is not an integer type");
        property.is_list = true;
        property.count_type = *parsed;
      }
      const std::optional<PlyType> parsed = parse_type(type);
      require_input(parsed.has_value(), at_line + ": type '" + printable(type) +
                                            "' is not one of char, uchar, short, ushort, int, uint, "
                                            "float, double (or int8 ... float64)");
      property.type = *parsed;
      require_input(static_cast<bool>(words >> property.name), at_line + ": the property has no name");
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw InputError(at_line + ": '" + printable(keyword) +
                       "' is not format, element, property, comment, obj_info or end_header");
    }
  }
  throw InputError(where + "the PLY header has no 'end_header' line (a truncated or corrupt file)");
}

/// Reads a PLY body's values one at a time, in the file's format.
class PlyBodyReader {
 public:
  PlyBodyReader(const std::string& bytes, std::size_t offset, PlyFormat format)
      : bytes_(bytes), position_(offset), format_(format) {}

  /// The next value, read as `type`; nullopt with `problem_` set when it is missing or malformed.
  std::optional<double> read(PlyType type) {
    return format_ == PlyFormat::kAscii ? read_ascii(type) : read_binary(type);
  }

  /// Moves past `count` values of `type`; false with `problem_` set when the file ends first.
  bool skip(std::uint64_t count, PlyType type) {
    if (format_ != PlyFormat::kAscii) {
      if (count > (bytes_.size() - position_) / byte_size(type)) return ends_early();
      position_ += count * byte_size(type);
      return true;
    }
    for (std::uint64_t i = 0; i < count; ++i)
      if (!read_ascii(type)) return false;
    return true;
  }

  const std::string& problem() const { return problem_; }

 private:
  bool ends_early() {
    problem_ = "the file ends here (a truncated file)";
    return false;
  }

  std::optional<double> read_ascii(PlyType type) {
    const auto is_space = [](char c) {
      return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
    };
    while (position_ < bytes_.size() && is_space(bytes_[position_])) ++position_;
    std::size_t end = position_;
    while (end < bytes_.size() && !is_space(bytes_[end])) ++end;
    if (end == position_) return ends_early(), std::nullopt;
    const std::string_view token(bytes_.data() + position_, end - position_);
    position_ = end;
    const char* first = token.data() + (token.size() > 1 && token[0] == '+' ? 1 : 0);
    double value = 0.0;
    const auto [last, error] = std::from_chars(first, token.data() + token.size(), value);
    if (error != std::errc() || last != token.data() + token.size()) {
      problem_ = "'" + printable(token).append("' is not a number");
      return std::nullopt;
    }
    if (is_integral(type)) {
      const auto [lowest, highest] = integral_range(type);
      if (!(value >= lowest && value <= highest && value == std::floor(value))) {
        problem_ = "'" + printable(token).append("' is not an integer of the declared type");
        return std::nullopt;
      }
    }
    return value;
  }

  std::optional<double> read_binary(PlyType type) {
    const int size = byte_size(type);
    if (bytes_.size() - position_ < static_cast<std::size_t>(size)) return ends_early(), std::nullopt;
    std::array<unsigned char, 8> raw{};
    std::memcpy(raw.data(), bytes_.data() + position_, size);
    position_ += size;
    const bool little_endian_file = format_ == PlyFormat::kBinaryLittleEndian;
    if (little_endian_file != (__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__))
      std::reverse(raw.begin(), raw.begin() + size);
    const auto as = [&raw](auto value) {
      std::memcpy(&value, raw.data(), sizeof value);
      return static_cast<double>(value);
    };
    switch (type) {
      case PlyType::kInt8:
        return as(std::int8_t{});
      case PlyType::kUint8:
        return as(std::uint8_t{});
      case PlyType::kInt16:
        return as(std::int16_t{});
      case PlyType::kUint16:
        return as(std::uint16_t{});
      case PlyType::kInt32:
        return as(std::int32_t{});
      case PlyType::kUint32:
        return as(std::uint32_t{});
      case PlyType::kFloat32:
        return as(float{});
      case PlyType::kFloat64:
        return as(double{});
    }
    return std::nullopt;
  }

  const std::string& bytes_;
  std::size_t position_;
  PlyFormat format_;
  std::string problem_;
};

/// Index of the property called one of `names` in `element` (scalar or list as asked), or -1.
int find_property(const PlyElement& element, std::initializer_list<const char*> names, bool is_list) {
  for (std::size_t p = 0; p < element.properties.size(); ++p)
    for (const char* name : names)
      if (element.properties[p].name == name && element.properties[p].is_list == is_list)
        return static_cast<int>(p);
  return -1;
}

}  // namespace

std::vector<TriangleMesh> read_ply(const std::filesystem::path& path, const Eigen::Vector3d& scale) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  require_input(in.good(), "mesh '" + file + "': cannot open the file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const PlyHeader header = read_header(bytes, file);

  const PlyElement* vertex_element = nullptr;
  const PlyElement* face_element = nullptr;
  for (const PlyElement& element : header.elements) {
    const PlyElement*& slot = element.name == "vertex" ? vertex_element : face_element;
    if (element.name != "vertex" && element.name != "face") continue;
    require_input(slot == nullptr,
                  "mesh '" + file + "': the PLY header has two '" + element.name + "' elements");
    slot = &element;
  }
  require_input(vertex_element != nullptr, "mesh '" + file + "': the PLY header has no 'vertex' element");
  const std::array<int, 3> coordinate = {find_property(*vertex_element, {"x"}, false),
                                         find_property(*vertex_element, {"y"}, false),
                                         find_property(*vertex_element, {"z"}, false)};
  require_input(coordinate[0] >= 0 && coordinate[1] >= 0 && coordinate[2] >= 0,
                "mesh '" + file + "': the PLY 'vertex' element lacks one of the scalar properties x, y, z");
  require_input(vertex_element->count <= static_cast<std::uint64_t>(std::numeric_limits<int>::max()),
                "mesh '" + file + "': the PLY 'vertex' element has more than 2^31 - 1 entries");
  const double num_vertices = static_cast<double>(vertex_element->count);
  int corners = -1;
  if (face_element != nullptr) {
    corners = find_property(*face_element, {"vertex_indices", "vertex_index"}, true);
    require_input(corners >= 0 && is_integral(face_element->properties[corners].type),
                  "mesh '" + file + "': the PLY 'face' element has no integer list 'vertex_indices'");
  }

  PlyBodyReader reader(bytes, header.body_offset, header.format);
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> polygon;
  for (const PlyElement& element : header.elements) {
    if (element.properties.empty()) continue;
    const bool is_vertex = &element == vertex_element;
    const bool is_face = &element == face_element;
    for (std::uint64_t entry = 0; entry < element.count; ++entry) {
      Eigen::Vector3d point = Eigen::Vector3d::Zero();
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        const auto fail = [&] {
          throw InputError("mesh '" + file + "': " + element.name + " " + std::to_string(entry) +
                           ", property '" + property.name + "': " + reader.problem());
        };
        if (!property.is_list) {
          const std::optional<double> value = reader.read(property.type);
          if (!value) fail();
          for (int k = 0; k < 3; ++k)
            if (is_vertex && coordinate[k] == static_cast<int>(p)) point[k] = *value * scale[k];
          continue;
        }
        const std::optional<double> count = reader.read(property.count_type);
        if (!count) fail();
        // A signed or floating count type can hold what no list has (fuzz_mesh_ply: -1, which the cast
        // below made undefined). 10^15 only keeps the cast defined: a count beyond the file fails in skip
        // and read.
        require_input(*count >= 0 && *count <= 1e15 && *count == std::floor(*count),
                      "mesh '" + file + "': " + element.name + " " + std::to_string(entry) + ", property '" +
                          property.name + "': list count " + std::to_string(*count) + " is not a count");
        if (!is_face || static_cast<int>(p) != corners) {
          if (!reader.skip(static_cast<std::uint64_t>(*count), property.type)) fail();
          continue;
        }
        polygon.clear();
        for (double c = 0; c < *count; ++c) {
          const std::optional<double> index = reader.read(property.type);
          if (!index) fail();
          require_input(*index >= 0 && *index < num_vertices,
                        "mesh '" + file + "': face " + std::to_string(entry) + " refers to vertex " +
                            std::to_string(static_cast<long long>(*index)) + " but the file has " +
                            std::to_string(vertex_element->count) + " vertices");
          polygon.push_back(static_cast<int>(*index));
        }
        for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
          triangles.push_back({polygon[0], polygon[k], polygon[k + 1]});
      }
      if (is_vertex) {
        require_usable_vertex(point, [&] { return "mesh '" + file + "': vertex " + std::to_string(entry); });
        vertices.push_back(point);
      }
    }
  }

  TriangleMesh piece;
  piece.vertices.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t v = 0; v < vertices.size(); ++v)
    piece.vertices.row(static_cast<Eigen::Index>(v)) = vertices[v];
  piece.faces.resize(static_cast<Eigen::Index>(triangles.size()), 3);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) piece.faces(static_cast<Eigen::Index>(f), k) = triangles[f][k];
  std::vector<TriangleMesh> pieces;
  if (piece.num_faces() > 0) pieces.push_back(std::move(piece));
  return pieces;
}

}  // namespace dexsynth::detail
