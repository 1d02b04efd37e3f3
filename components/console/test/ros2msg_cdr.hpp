// A generic CDR decoder driven by a ROS 2 message definition (schemaEncoding "ros2msg"): what a client such
// as Foxglove does with the schema text the console advertises. It knows nothing of the rig's types; the
// protocol test decodes the console's messageData with it and compares with the typed decode.
//
//   Ros2MsgSchema schema = Ros2MsgSchema::parse("sensor_msgs/msg/JointState", advertised_schema_text);
//   MsgValue v = schema.decode(cdr_bytes);                 // with the 4-byte encapsulation header
//   double hip = v.field("position").at(0).number();       // radians, as on the wire
//   std::string f = v.field("header").field("frame_id").text();
//
// Covered: the primitive types (bool, byte, char, int8..uint64, float32, float64), string (and bounded
// string<=N), fixed arrays T[N], bounded T[<=N] and unbounded T[] sequences, nested types from the
// definition's "MSG: pkg/Name" sections (or the same package by bare name), constants skipped. Little-
// and big-endian plain CDR (XCDR1, encapsulation 0x0000 / 0x0001). Malformed input: std::runtime_error.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace rehab::console::test {

class MsgValue final {
 public:
  using List = std::vector<MsgValue>;
  using Struct = std::vector<std::pair<std::string, MsgValue>>;

  MsgValue() = default;
  static MsgValue of_number(double v) { return MsgValue(Data(v)); }
  static MsgValue of_integer(std::int64_t v) { return MsgValue(Data(v)); }
  static MsgValue of_unsigned(std::uint64_t v) { return MsgValue(Data(v)); }
  static MsgValue of_text(std::string v) { return MsgValue(Data(std::move(v))); }
  static MsgValue of_list(List v) { return MsgValue(Data(std::make_shared<List>(std::move(v)))); }
  static MsgValue of_struct(Struct v) { return MsgValue(Data(std::make_shared<Struct>(std::move(v)))); }

  double number() const {
    if (const auto* d = std::get_if<double>(&data_)) return *d;
    if (const auto* i = std::get_if<std::int64_t>(&data_)) return static_cast<double>(*i);
    if (const auto* u = std::get_if<std::uint64_t>(&data_)) return static_cast<double>(*u);
    throw std::runtime_error("not a number");
  }
  std::uint64_t unsigned_value() const {
    if (const auto* u = std::get_if<std::uint64_t>(&data_)) return *u;
    if (const auto* i = std::get_if<std::int64_t>(&data_); i && *i >= 0)
      return static_cast<std::uint64_t>(*i);
    throw std::runtime_error("not an unsigned integer");
  }
  const std::string& text() const {
    if (const auto* s = std::get_if<std::string>(&data_)) return *s;
    throw std::runtime_error("not a string");
  }
  const List& list() const {
    if (const auto* l = std::get_if<std::shared_ptr<List>>(&data_)) return **l;
    throw std::runtime_error("not an array");
  }
  const MsgValue& at(std::size_t i) const { return list().at(i); }
  const MsgValue& field(const std::string& name) const {
    const auto* s = std::get_if<std::shared_ptr<Struct>>(&data_);
    if (!s) throw std::runtime_error("not a message (asked for field " + name + ")");
    for (const auto& [k, v] : **s)
      if (k == name) return v;
    throw std::runtime_error("no field " + name);
  }
  std::vector<double> numbers() const {
    std::vector<double> out;
    for (const MsgValue& v : list()) out.push_back(v.number());
    return out;
  }
  std::vector<std::string> texts() const {
    std::vector<std::string> out;
    for (const MsgValue& v : list()) out.push_back(v.text());
    return out;
  }

 private:
  using Data = std::variant<std::monostate, double, std::int64_t, std::uint64_t, std::string,
                            std::shared_ptr<List>, std::shared_ptr<Struct>>;
  explicit MsgValue(Data d) : data_(std::move(d)) {}
  Data data_;
};

class Ros2MsgSchema final {
 public:
  // `root` "pkg/msg/Name" or "pkg/Name"; `text` the definition: the root's fields, then for each nested type
  // a line of '=' and "MSG: pkg/Name" and its fields.
  static Ros2MsgSchema parse(const std::string& root, const std::string& text) {
    Ros2MsgSchema s;
    s.root_ = short_name(root);
    std::string current = s.root_;
    s.types_[current];
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
      line = trim(line);
      if (line.empty()) continue;
      if (line.find_first_not_of('=') == std::string::npos) continue;  // the separator
      if (line.rfind("MSG:", 0) == 0) {
        current = short_name(trim(line.substr(4)));
        s.types_[current];
        continue;
      }
      std::istringstream words(line);
      std::string type, name;
      if (!(words >> type >> name))
        throw std::runtime_error("definition of " + current + ": bad line '" + line + "'");
      if (name.find('=') != std::string::npos) continue;  // a constant: NAME=value
      std::string rest;
      if (words >> rest && rest[0] == '=') continue;  // a constant written "NAME = value"
      s.types_[current].push_back(parse_field(type, name, current));
    }
    for (const auto& [type_name, fields] : s.types_)
      for (const Field& f : fields)
        if (f.kind == Kind::kNested && !s.types_.count(f.nested))
          throw std::runtime_error(type_name + "." + f.name + ": type " + f.nested +
                                   " is not in the definition");
    return s;
  }

  MsgValue decode(const std::vector<std::uint8_t>& cdr) const {
    if (cdr.size() < 4) throw std::runtime_error("no encapsulation header");
    if (cdr[0] != 0 || cdr[1] > 1)
      throw std::runtime_error("not plain CDR (encapsulation " + std::to_string(cdr[0]) + "," +
                               std::to_string(cdr[1]) + ")");
    Cursor c{cdr.data() + 4, cdr.size() - 4, 0, cdr[1] == 1};
    return decode_struct(root_, c, 0);
  }

 private:
  enum class Kind { kPrimitive, kString, kNested };
  enum class ArrayKind { kNone, kFixed, kSequence };
  struct Field {
    std::string name;
    Kind kind = Kind::kPrimitive;
    std::string primitive;  // "float64", ...
    std::string nested;     // "pkg/Name"
    ArrayKind array = ArrayKind::kNone;
    std::size_t fixed = 0;
  };
  struct Cursor {
    const std::uint8_t* data;
    std::size_t size;
    std::size_t pos;
    bool little;
  };

  static std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
  }
  // "pkg/msg/Name" -> "pkg/Name"
  static std::string short_name(const std::string& n) {
    const auto first = n.find('/');
    const auto last = n.rfind('/');
    if (first == std::string::npos) return n;
    return n.substr(0, first) + n.substr(last);
  }
  static bool is_primitive(const std::string& t) {
    static const char* k[] = {"bool",  "byte",   "char",  "int8",   "uint8",   "int16",  "uint16",
                              "int32", "uint32", "int64", "uint64", "float32", "float64"};
    for (const char* p : k)
      if (t == p) return true;
    return false;
  }
  static Field parse_field(std::string type, const std::string& name, const std::string& in_type) {
    Field f;
    f.name = name;
    if (const auto br = type.find('['); br != std::string::npos) {
      const std::string inside = type.substr(br + 1, type.size() - br - 2);
      if (type.back() != ']') throw std::runtime_error(in_type + "." + name + ": bad array type " + type);
      type = type.substr(0, br);
      if (inside.empty() || inside.rfind("<=", 0) == 0) {
        f.array = ArrayKind::kSequence;
      } else {
        f.array = ArrayKind::kFixed;
        f.fixed = std::stoul(inside);
      }
    }
    if (const auto le = type.find("<="); le != std::string::npos) type = type.substr(0, le);  // string<=N
    if (type == "string" || type == "wstring") {
      if (type == "wstring") throw std::runtime_error(in_type + "." + name + ": wstring is not covered");
      f.kind = Kind::kString;
    } else if (is_primitive(type)) {
      f.primitive = type;
    } else {
      f.kind = Kind::kNested;
      // "Name" alone: the package of the type that uses it; "pkg/Name" or "pkg/msg/Name" as given.
      f.nested = type.find('/') == std::string::npos ? in_type.substr(0, in_type.find('/')) + "/" + type
                                                     : short_name(type);
    }
    return f;
  }

  static void align(Cursor& c, std::size_t n) { c.pos = (c.pos + n - 1) / n * n; }
  static void need(const Cursor& c, std::size_t n) {
    if (c.pos + n > c.size) throw std::runtime_error("truncated at byte " + std::to_string(c.pos + 4));
  }
  static std::uint64_t read_uint(Cursor& c, std::size_t n) {
    align(c, n);
    need(c, n);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t b = c.data[c.pos + (c.little ? i : n - 1 - i)];
      v |= b << (8 * i);
    }
    c.pos += n;
    return v;
  }
  static MsgValue read_primitive(const std::string& t, Cursor& c) {
    if (t == "bool" || t == "byte" || t == "char" || t == "uint8")
      return MsgValue::of_unsigned(read_uint(c, 1));
    if (t == "int8") return MsgValue::of_integer(static_cast<std::int8_t>(read_uint(c, 1)));
    if (t == "uint16") return MsgValue::of_unsigned(read_uint(c, 2));
    if (t == "int16") return MsgValue::of_integer(static_cast<std::int16_t>(read_uint(c, 2)));
    if (t == "uint32") return MsgValue::of_unsigned(read_uint(c, 4));
    if (t == "int32") return MsgValue::of_integer(static_cast<std::int32_t>(read_uint(c, 4)));
    if (t == "uint64") return MsgValue::of_unsigned(read_uint(c, 8));
    if (t == "int64") return MsgValue::of_integer(static_cast<std::int64_t>(read_uint(c, 8)));
    if (t == "float32") {
      const auto bits = static_cast<std::uint32_t>(read_uint(c, 4));
      float f = 0;
      std::memcpy(&f, &bits, 4);
      return MsgValue::of_number(f);
    }
    const std::uint64_t bits = read_uint(c, 8);  // float64
    double d = 0;
    std::memcpy(&d, &bits, 8);
    return MsgValue::of_number(d);
  }
  static MsgValue read_string(Cursor& c) {
    const auto n = static_cast<std::size_t>(read_uint(c, 4));  // bytes, with the terminating NUL
    need(c, n);
    if (n == 0 || c.data[c.pos + n - 1] != 0) throw std::runtime_error("string without its NUL");
    std::string s(reinterpret_cast<const char*>(c.data + c.pos), n - 1);
    c.pos += n;
    return MsgValue::of_text(std::move(s));
  }
  MsgValue read_one(const Field& f, Cursor& c, int depth) const {
    if (f.kind == Kind::kString) return read_string(c);
    if (f.kind == Kind::kNested) return decode_struct(f.nested, c, depth + 1);
    return read_primitive(f.primitive, c);
  }
  MsgValue decode_struct(const std::string& type, Cursor& c, int depth) const {
    if (depth > 32) throw std::runtime_error("nesting deeper than 32");
    const auto it = types_.find(type);
    if (it == types_.end()) throw std::runtime_error("type " + type + " is not in the definition");
    MsgValue::Struct out;
    for (const Field& f : it->second) {
      if (f.array == ArrayKind::kNone) {
        out.emplace_back(f.name, read_one(f, c, depth));
        continue;
      }
      const std::size_t n =
          f.array == ArrayKind::kFixed ? f.fixed : static_cast<std::size_t>(read_uint(c, 4));
      if (n > c.size) throw std::runtime_error(type + "." + f.name + ": " + std::to_string(n) + " elements");
      MsgValue::List items;
      for (std::size_t i = 0; i < n; ++i) items.push_back(read_one(f, c, depth));
      out.emplace_back(f.name, MsgValue::of_list(std::move(items)));
    }
    return MsgValue::of_struct(std::move(out));
  }

  std::string root_;
  std::map<std::string, std::vector<Field>> types_;
};

}  // namespace rehab::console::test
