// A minimal walk of a C3D file's parameter records, independent of the reader (io/src/c3d.cpp): for tests
// that corrupt a real file at a known field, and for the fuzz seeds that shrink one (tests/fuzz).
//   const std::size_t at = rehab::io::test::data_offset(bytes, record_offset(bytes, "POINT", "RATE"));
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rehab::io::test {

// Byte offset of the parameter record GROUP:NAME in an Intel file (a minimal walk, independent of the
// reader).
inline std::size_t record_offset(const std::vector<std::uint8_t>& b, const std::string& group,
                                 const std::string& name) {
  std::size_t position = (static_cast<std::size_t>(b[0]) - 1) * 512 + 4;
  int group_id = 0;
  std::vector<std::pair<std::size_t, std::pair<int, std::string>>> records;
  while (true) {
    const int length = std::abs(static_cast<int>(static_cast<std::int8_t>(b[position])));
    const int id = static_cast<std::int8_t>(b[position + 1]);
    if (length == 0) break;
    const std::string record_name(b.begin() + static_cast<std::ptrdiff_t>(position + 2),
                                  b.begin() + static_cast<std::ptrdiff_t>(position + 2 + length));
    if (id < 0 && record_name == group) group_id = -id;
    records.push_back({position, {id, record_name}});
    const std::size_t field = position + 2 + static_cast<std::size_t>(length);
    const int next = static_cast<std::int16_t>(b[field] | b[field + 1] << 8);
    if (next <= 0) break;
    position = field + static_cast<std::size_t>(next);
  }
  for (const auto& [offset, record] : records) {
    if (record.first == group_id && record.second == name) return offset;
  }
  throw std::runtime_error("no C3D parameter record " + group + ":" + name);
}

// Offset of the first data byte of a parameter record.
inline std::size_t data_offset(const std::vector<std::uint8_t>& b, std::size_t record) {
  const std::size_t length =
      static_cast<std::size_t>(std::abs(static_cast<int>(static_cast<std::int8_t>(b[record]))));
  const std::size_t type_field = record + 2 + length + 2;
  return type_field + 2 + b[type_field + 1];
}

}  // namespace rehab::io::test
