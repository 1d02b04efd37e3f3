// Build-time generator: the ROS 2 .msg text of every struct in idl/*.idl (the one place the rig's types are
// defined), as a C++ table for the MCAP writer's embedded message definitions (docs/FORMATS.md "Bags").
// It reads the subset of IDL that rosidl emits and idl/ uses: nested modules, structs of plain members
// (primitives, strings, sequence<T>, fixed-size arrays T name[N], other structs) and `<Struct>_Constants`
// modules of consts; anything else is an error naming the file and the token, so a new construct cannot be
// dropped silently.
//
//   rehab_idl_to_msg <out.cpp> <idl root> sensor_msgs/msg/JointState.idl std_msgs/msg/Header.idl ...
#include <cctype>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

struct Message {
  std::string full_name;  // sensor_msgs/msg/JointState
  std::vector<std::string> constants;
  std::vector<std::string> fields;
  std::set<std::string> dependencies;  // full names
};

std::vector<std::string> tokenize(const std::string& text, const std::string& file) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (text.compare(i, 2, "//") == 0 || c == '#') {  // comments and #include lines
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (text.compare(i, 2, "/*") == 0) {
      const std::size_t end = text.find("*/", i + 2);
      if (end == std::string::npos) throw std::runtime_error(file + ": unterminated /* comment");
      i = end + 2;
    } else if (text.compare(i, 2, "::") == 0) {
      out.emplace_back("::");
      i += 2;
    } else if (c == '"') {
      const std::size_t end = text.find('"', i + 1);
      if (end == std::string::npos) throw std::runtime_error(file + ": unterminated string literal");
      out.push_back(text.substr(i, end - i + 1));
      i = end + 1;
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') {
      std::size_t j = i;
      while (j < text.size() && (std::isalnum(static_cast<unsigned char>(text[j])) || text[j] == '_' ||
                                 text[j] == '-' || text[j] == '.'))
        ++j;
      out.push_back(text.substr(i, j - i));
      i = j;
    } else if (std::string("{};<>=,@()[]").find(c) != std::string::npos) {
      out.emplace_back(1, c);
      ++i;
    } else {
      throw std::runtime_error(file + ": unexpected character '" + std::string(1, c) + "'");
    }
  }
  return out;
}

class Parser final {
 public:
  Parser(std::vector<std::string> tokens, std::string file) : t_(std::move(tokens)), file_(std::move(file)) {}

  void parse(std::map<std::string, Message>& out) {
    while (pos_ < t_.size()) declaration(out);
  }

 private:
  const std::string& peek() const {
    static const std::string kEnd = "<end of file>";
    return pos_ < t_.size() ? t_[pos_] : kEnd;
  }
  std::string take() {
    if (pos_ >= t_.size()) fail("unexpected end of file");
    return t_[pos_++];
  }
  void expect(const std::string& token) {
    const std::string got = take();
    if (got != token) fail("expected '" + token + "', found '" + got + "'");
  }
  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(file_ + ": " + what); }

  std::string scope_name(const std::string& name) const {
    std::string s;
    for (const std::string& m : modules_) s += m + "/";
    return s + name;
  }

  void declaration(std::map<std::string, Message>& out) {
    const std::string keyword = take();
    if (keyword == "module") {
      const std::string name = take();
      expect("{");
      modules_.push_back(name);
      while (peek() != "}") declaration(out);
      expect("}");
      expect(";");
      modules_.pop_back();
    } else if (keyword == "struct") {
      const std::string name = take();
      Message& m = out[scope_name(name)];
      m.full_name = scope_name(name);
      expect("{");
      while (peek() != "}") m.fields.push_back(member(m));
      expect("}");
      expect(";");
    } else if (keyword == "const") {
      // Only inside `<Struct>_Constants`, as rosidl writes them.
      const std::string& owner_module = modules_.empty() ? std::string() : modules_.back();
      const std::string suffix = "_Constants";
      if (owner_module.size() <= suffix.size() ||
          owner_module.compare(owner_module.size() - suffix.size(), suffix.size(), suffix) != 0)
        fail("a const outside a <Struct>_Constants module");
      const std::string owner = owner_module.substr(0, owner_module.size() - suffix.size());
      std::vector<std::string> saved = modules_;
      modules_.pop_back();
      Message& m = out[scope_name(owner)];
      m.full_name = scope_name(owner);
      modules_ = saved;
      const std::string type = msg_type(m);
      const std::string name = take();
      expect("=");
      const std::string value = take();
      expect(";");
      m.constants.push_back(type + " " + name + "=" + value);
    } else {
      fail("'" + keyword + "' is not a declaration this generator understands (module, struct, const)");
    }
  }

  std::string member(Message& m) {
    if (peek() == "@")
      fail("annotations are not supported (found @" + (pos_ + 1 < t_.size() ? t_[pos_ + 1] : "") + ")");
    const std::string type = msg_type(m);
    const std::string name = take();
    std::string array;
    if (peek() == "[") {  // double orientation_covariance[9] -> float64[9] orientation_covariance
      take();
      const std::string size = take();
      if (size.empty() || size.find_first_not_of("0123456789") != std::string::npos || size == "0")
        fail("array size '" + size + "' of member " + name + " is not a positive integer");
      expect("]");
      if (peek() == "[") fail("multi-dimensional arrays are not supported (member " + name + ")");
      array = "[" + size + "]";
    }
    expect(";");
    return type + array + " " + name;
  }

  // An IDL type at the current position as its .msg spelling; records a struct type as a dependency.
  std::string msg_type(Message& m) {
    const std::string first = take();
    if (first == "sequence") {
      expect("<");
      const std::string element = msg_type(m);
      if (peek() == ",") fail("bounded sequences are not supported");
      expect(">");
      return element + "[]";
    }
    if (first == "unsigned") {
      const std::string second = take();
      if (second == "short") return "uint16";
      if (second == "long") {
        if (peek() == "long") {
          take();
          return "uint64";
        }
        return "uint32";
      }
      fail("'unsigned " + second + "' is not an IDL integer type");
    }
    if (first == "long") {
      if (peek() == "long") {
        take();
        return "int64";
      }
      return "int32";
    }
    static const std::map<std::string, std::string> kPrimitives = {
        {"boolean", "bool"},  {"octet", "uint8"},    {"char", "char"},     {"short", "int16"},
        {"float", "float32"}, {"double", "float64"}, {"string", "string"}, {"int8", "int8"},
        {"uint8", "uint8"},   {"int16", "int16"},    {"uint16", "uint16"}, {"int32", "int32"},
        {"uint32", "uint32"}, {"int64", "int64"},    {"uint64", "uint64"}, {"wstring", "wstring"}};
    const auto it = kPrimitives.find(first);
    if (it != kPrimitives.end()) {
      if (first == "string" && peek() == "<") fail("bounded strings are not supported");
      return it->second;
    }
    // A scoped struct: pkg::msg::Name -> .msg "pkg/Name", dependency "pkg/msg/Name".
    std::vector<std::string> parts{first};
    while (peek() == "::") {
      take();
      parts.push_back(take());
    }
    if (parts.size() != 3 || parts[1] != "msg")
      fail("type '" + first + "' is neither a primitive nor a scoped pkg::msg::Name");
    m.dependencies.insert(parts[0] + "/msg/" + parts[2]);
    return parts[0] + "/" + parts[2];
  }

  std::vector<std::string> t_;
  std::string file_;
  std::size_t pos_ = 0;
  std::vector<std::string> modules_;
};

// A raw string literal delimiter that cannot occur in `.msg` text (no parentheses there).
std::string literal(const std::string& text) { return "R\"rehab(" + text + ")rehab\""; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: rehab_idl_to_msg <out.cpp> <idl root> <relative .idl>...\n";
    return 2;
  }
  try {
    std::map<std::string, Message> messages;
    for (int i = 3; i < argc; ++i) {
      const std::string path = std::string(argv[2]) + "/" + argv[i];
      std::ifstream in(path);
      if (!in) throw std::runtime_error(path + ": cannot read");
      std::stringstream text;
      text << in.rdbuf();
      Parser(tokenize(text.str(), path), path).parse(messages);
    }
    std::ostringstream out;
    out << "// Generated at build time by rehab_idl_to_msg from idl/*.idl: never edit, never commit.\n"
        << "#include \"rehab/bag/message_definitions.hpp\"\n\nnamespace rehab::bag {\n\n"
        << "const std::vector<MessageSpec>& idl_message_specs() {\n"
        << "  static const std::vector<MessageSpec> specs = {\n";
    for (const auto& [name, m] : messages) {
      if (m.fields.empty()) throw std::runtime_error(name + ": constants without a struct");
      std::string text;
      for (const std::string& c : m.constants) text += c + "\n";
      for (const std::string& f : m.fields) text += f + "\n";
      out << "      {\"" << name << "\",\n       " << literal(text) << ",\n       {";
      bool first = true;
      for (const std::string& d : m.dependencies) {
        if (messages.count(d) == 0)
          throw std::runtime_error(name + ": depends on " + d + ", not in the IDL files");
        out << (first ? "" : ", ") << "\"" << d << "\"";
        first = false;
      }
      out << "}},\n";
    }
    out << "  };\n  return specs;\n}\n\n}  // namespace rehab::bag\n";
    const std::string out_path = argv[1];
    std::ofstream f(out_path + ".tmp");
    f << out.str();
    f.close();
    if (!f || std::rename((out_path + ".tmp").c_str(), out_path.c_str()) != 0)
      throw std::runtime_error(out_path + ": cannot write");
  } catch (const std::exception& e) {
    std::cerr << "rehab_idl_to_msg: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
