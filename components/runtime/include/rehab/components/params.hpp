// Component parameters from a ROS 2-style params file, with command-line overrides.
//
//   # components/config/mapper.params.yaml
//   mapper:                       # the node name ("/**" applies to every node)
//     ros__parameters:
//       model:
//         file: out/model.yaml    # nested maps flatten to dotted names: model.file
//
//   Params p = Params::from_yaml_file("mapper.params.yaml", "mapper");
//   p.set_override("model.file=other.yaml");              // --param model.file=other.yaml
//   std::string file = p.get_string("model.file", "");   // declares the name with its default
//   p.check_all_declared();                               // an unknown name is an error
//
// Every value is kept as text and parsed on get_*: a value that does not parse as the type asked for, or is
// out of the range given, is an InputError naming the parameter and where its value came from.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace rehab::components {

class Params final {
 public:
  Params() = default;
  // Missing file, malformed YAML, no `<node>` / `/**` entry with `ros__parameters`, or a sequence value:
  // InputError.
  static Params from_yaml_file(const std::string& path, const std::string& node);
  static Params from_yaml_text(const std::string& text, const std::string& source, const std::string& node);

  // "name=value"; the value may be empty. Later settings of a name win. `source`: where the assignment
  // came from, as a mistake's message names it.
  void set_override(const std::string& assignment, const std::string& source = "--param");
  void set(const std::string& name, const std::string& value, const std::string& source);

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  // Every name set (by the file, set or set_override), sorted: what `rehab launch --check` compares with a
  // component's own params file.
  std::vector<std::string> names() const;
  std::string get_string(const std::string& name, const std::string& fallback);
  bool get_bool(const std::string& name, bool fallback);
  double get_double(const std::string& name, double fallback, double min, double max);
  std::int64_t get_int(const std::string& name, std::int64_t fallback, std::int64_t min, std::int64_t max);

  // Throws InputError listing every set name no get_* asked for.
  void check_all_declared() const;

  // Every declared name with its effective value, sorted: for logs and diagnostics.
  std::vector<std::pair<std::string, std::string>> effective() const;

 private:
  struct Value {
    std::string text;
    std::string source;  // "FILE" or "--param"
  };
  const Value* find(const std::string& name);

  std::map<std::string, Value> values_;
  std::map<std::string, std::string> declared_;  // name -> effective value as text
};

}  // namespace rehab::components
