#include "rehab/bag/message_definitions.hpp"

#include <functional>
#include <set>

namespace rehab::bag {

namespace {

const MessageSpec* find_spec(const std::string& full_name) {
  for (const MessageSpec& s : idl_message_specs())
    if (s.full_name == full_name) return &s;
  return nullptr;
}

// "pkg/msg/Name" -> "pkg/Name", the spelling of .msg fields and of rosbag2's "MSG:" lines.
std::string short_name(const std::string& full_name) {
  const std::size_t first = full_name.find('/');
  const std::size_t last = full_name.rfind('/');
  return full_name.substr(0, first) + full_name.substr(last);
}

}  // namespace

std::string message_definition(const std::string& ros_type) {
  const MessageSpec* root = find_spec(ros_type);
  if (root == nullptr) return "";
  // Depth first, each dependency once, in the sorted order of each type's dependencies (as rosbag2).
  std::set<std::string> seen;
  std::function<std::string(const MessageSpec&)> append = [&](const MessageSpec& spec) {
    std::string text = spec.msg_text;
    for (const std::string& dep : spec.dependencies) {
      if (!seen.insert(dep).second) continue;
      const MessageSpec* d = find_spec(dep);  // the generator checked that every dependency exists
      text += "\n" + std::string(80, '=') + "\nMSG: " + short_name(dep) + "\n";
      if (d != nullptr) text += append(*d);
    }
    return text;
  };
  return append(*root);
}

}  // namespace rehab::bag
