// rehab::bag: every size a bag file states is bounded by what its bytes can hold (docs/FORMATS.md "Bags",
// "Sizes a file states"). Each test hand-makes a file whose field claims a huge size and checks the reader
// refuses it with an error naming the file and the field, without a big allocation: this binary replaces the
// global operator new to record the largest single allocation (what std::vector and std::string ask for;
// libzstd's and liblz4's fixed-size contexts use malloc and are not counted).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include "../../../core/test/largest_allocation.hpp"
#include "../../../core/test/temp_dir.hpp"
#include "error_of.hpp"
#include "rehab/bag/mcap.hpp"

namespace rehab::bag {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr std::uint64_t kGiB = 1ull << 30;

void le(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

// An MCAP file (mcap.dev/spec) holding one Chunk record, worked out field by field:
//   magic         89 4D 43 41 50 30 0D 0A                        ("\x89MCAP0\r\n")
//   Header        01 | 0C 00 00 00 00 00 00 00 |                 (opcode 0x01, content length 12 =
//                 04 00 00 00 72 6F 73 32 | 00 00 00 00          profile "ros2" 4+4, library "" 4+0)
//   Chunk         06 | length (8) | message_start_time u64 0 | message_end_time u64 0 |
//                 uncompressed_size u64 | uncompressed_crc u32 0 (not checked) | compression str |
//                 records length u64 | records                   (content length 8+8+8+4+4+|c|+8+|records|)
//   Data End      0F | 04 00 00 00 00 00 00 00 | 00 00 00 00     (data_section_crc 0: not checked)
//   Footer        02 | 14 00 00 00 00 00 00 00 | summary_start u64 0 | summary_offset_start u64 0 |
//                 summary_crc u32 0                              (content length 20; no summary)
//   magic         89 4D 43 41 50 30 0D 0A
// The Chunk record starts at byte 8 + 9 + 12 = 29.
constexpr std::uint64_t kChunkAt = 29;

Bytes mcap_with_chunk(const std::string& compression, std::uint64_t uncompressed_size, const Bytes& records) {
  Bytes f = {0x89, 0x4D, 0x43, 0x41, 0x50, 0x30, 0x0D, 0x0A,               // magic
             0x01, 0x0C, 0,    0,    0,    0,    0,    0,    0,            // Header, length 12
             0x04, 0,    0,    0,    0x72, 0x6F, 0x73, 0x32, 0, 0, 0, 0};  // "ros2", ""
  f.push_back(0x06);
  le(f, 8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records.size(), 8);
  le(f, 0, 8);
  le(f, 0, 8);
  le(f, uncompressed_size, 8);
  le(f, 0, 4);
  le(f, compression.size(), 4);
  f.insert(f.end(), compression.begin(), compression.end());
  le(f, records.size(), 8);
  f.insert(f.end(), records.begin(), records.end());
  const Bytes tail = {0x0F, 0x04, 0,    0,    0,    0,    0,    0,   0, 0, 0, 0, 0,  // Data End
                      0x02, 0x14, 0,    0,    0,    0,    0,    0,   0,              // Footer, length 20
                      0,    0,    0,    0,    0,    0,    0,    0,   0, 0, 0, 0, 0,
                      0,    0,    0,    0,    0,    0,    0,  // 0, 0, crc 0
                      0x89, 0x4D, 0x43, 0x41, 0x50, 0x30, 0x0D, 0x0A};
  f.insert(f.end(), tail.begin(), tail.end());
  return f;
}

std::string write_file(const std::string& name, const Bytes& bytes) {
  const fs::path p = fs::path(test::process_temp_dir()) / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return p.string();
}

// The error of a strict read of `file`, and the largest allocation made while reading it.
std::pair<std::string, std::size_t> strict_read(const std::string& file) {
  g_largest_allocation = 0;
  const std::string error = error_of([&] { (void)mcap::read_file(file, false); });
  return {error, g_largest_allocation.load()};
}

// A zstd frame (RFC 8878 §3.1.1) of 9000 zero bytes, 11 bytes long:
//   28 B5 2F FD   magic 0xFD2FB528, little endian
//   60            Frame_Header_Descriptor 0b0110'0000: FCS_Field_Size flag 1 (2 bytes), Single_Segment 1
//                 (no Window_Descriptor; window = content size), no checksum, no dictionary
//   28 22         Frame_Content_Size - 256 = 9000 - 256 = 8744 = 0x2228
//   43 19 01      block header, 3 bytes little endian: Block_Size 9000 << 3 | Block_Type 1 (RLE) << 1 |
//                 Last_Block 1 = 72003 = 0x011943
//   00            the RLE byte, 9000 times
// 9000 zero bytes are 1000 MCAP records of opcode 0x00 and content length 0 (9 bytes each), which the reader
// skips as records it does not need: a chunk that reads cleanly.
const Bytes kZstdNineThousandZeros = {0x28, 0xB5, 0x2F, 0xFD, 0x60, 0x28, 0x22, 0x43, 0x19, 0x01, 0x00};

// An LZ4 frame (lz4_Frame_format.md) of 9 zero bytes, 24 bytes long:
//   04 22 4D 18   magic 0x184D2204, little endian
//   60            FLG: version 01, B.Indep 1, no block checksum, no content size, no content checksum
//   40            BD: Block MaxSize 4 (64 KiB)
//   82            HC: (xxHash32(60 40, seed 0) >> 8) & 0xFF
//   09 00 00 80   block size 9, highest bit set: the block is stored uncompressed
//   00 x 9        the block: one MCAP record of opcode 0x00, content length 0
//   00 00 00 00   EndMark
const Bytes kLz4NineZeros = {0x04, 0x22, 0x4D, 0x18, 0x60, 0x40, 0x82, 0x09, 0x00, 0x00, 0x80, 0x00,
                             0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};

TEST(BagBounds, HandMadeFramesReadCleanlyAtTheirTrueSize) {
  // The bounds refuse nothing a frame really holds: the same frames, stating their true size, read.
  for (const auto& [compression, frame, size] :
       {std::tuple{std::string("zstd"), kZstdNineThousandZeros, std::uint64_t{9000}},
        std::tuple{std::string("lz4"), kLz4NineZeros, std::uint64_t{9}},
        std::tuple{std::string(""), Bytes(9, 0), std::uint64_t{9}}}) {
    const std::string file =
        write_file("true_" + compression + ".mcap", mcap_with_chunk(compression, size, frame));
    const auto [error, largest] = strict_read(file);
    EXPECT_EQ(error, "") << compression;
  }
}

TEST(BagBounds, ZstdChunkClaimingAGibibyteIsRefusedWithoutAllocatingIt) {
  // The finding's shape (tests/fuzz/regressions/bag_mcap/), with zstd: 11 bytes that hold at most 9000.
  const std::string file = write_file("zstd_gib.mcap", mcap_with_chunk("zstd", kGiB, kZstdNineThousandZeros));
  const auto [error, largest] = strict_read(file);
  EXPECT_NE(
      error.find(file + ": damaged MCAP file: byte " + std::to_string(kChunkAt) +
                 ": Chunk (zstd, 11 bytes): uncompressed_size 1073741824 is more than its 11 bytes of zstd "
                 "frames can hold (at most 9000)"),
      std::string::npos)
      << error;
  EXPECT_LT(largest, 64u * 1024) << "the reader allocated " << largest << " bytes";
}

TEST(BagBounds, ZstdFrameStatingMoreThanItsBlocksHoldIsRefused) {
  // The same RLE block under a Frame_Content_Size of 1 GiB: Frame_Header_Descriptor A0 (FCS_Field_Size flag
  // 2: 4 bytes, Single_Segment 1), then 00 00 00 40 = 0x40000000. The window is the content size, so the
  // block maximum is 128 KiB and the 9000-byte RLE block is legal: only the stated size lies.
  const Bytes frame = {0x28, 0xB5, 0x2F, 0xFD, 0xA0, 0x00, 0x00, 0x00, 0x40, 0x43, 0x19, 0x01, 0x00};
  for (const std::uint64_t claimed : {std::uint64_t{9000}, kGiB}) {
    const std::string file = write_file("zstd_fcs.mcap", mcap_with_chunk("zstd", claimed, frame));
    const auto [error, largest] = strict_read(file);
    EXPECT_NE(
        error.find(": Chunk (zstd, 13 bytes): zstd frame at byte 0 states 1073741824 bytes of content, its "
                   "blocks hold at most 9000"),
        std::string::npos)
        << error;
    EXPECT_LT(largest, 64u * 1024);
  }
}

TEST(BagBounds, ZstdBlockPastTheChunkOrLargerThanItsFrameAllowsIsRefused) {
  // Cut after the block header: the RLE byte is missing.
  Bytes cut(kZstdNineThousandZeros.begin(), kZstdNineThousandZeros.end() - 1);
  std::string error = strict_read(write_file("zstd_cut.mcap", mcap_with_chunk("zstd", 9000, cut))).first;
  EXPECT_NE(error.find("zstd block at byte 7 extends past the chunk"), std::string::npos) << error;
  // Block_Size 9001 in a frame whose window (its content size, 9000) caps blocks at 9000:
  // 9001 << 3 | 1 << 1 | 1 = 72011 = 0x01194B.
  Bytes big = kZstdNineThousandZeros;
  big[7] = 0x4B;
  error = strict_read(write_file("zstd_big.mcap", mcap_with_chunk("zstd", 9000, big))).first;
  EXPECT_NE(error.find("zstd block at byte 7 of 9001 bytes is larger than its frame's block maximum 9000"),
            std::string::npos)
      << error;
}

TEST(BagBounds, Lz4ChunkClaimingAGibibyteIsRefusedWithoutAllocatingIt) {
  // The shared finding's exact fault: an lz4 chunk of 109 bytes claiming 2,113,929,388. Here 24 bytes, which
  // decode to at most 24 * 255 = 6120.
  const std::string file = write_file("lz4_gib.mcap", mcap_with_chunk("lz4", kGiB, kLz4NineZeros));
  const auto [error, largest] = strict_read(file);
  EXPECT_NE(
      error.find(": Chunk (lz4, 24 bytes): uncompressed_size 1073741824 is more than its 24 bytes of lz4 "
                 "frame can hold (lz4 expands at most 255-fold)"),
      std::string::npos)
      << error;
  EXPECT_LT(largest, 64u * 1024);
}

TEST(BagBounds, Lz4ChunkLyingWithinTheRatioGrowsItsBufferOnlyAsTheFrameFills) {
  // 16 stored blocks of 64 KiB zeros (block size 0x00010000 | 0x80000000: 00 00 01 80), 1 MiB. Claimed: 200
  // MiB, under 255 times the 1 MiB of frame. The buffer doubles from 64 KiB as the frame fills it and stops
  // at 2 MiB; it never asks for the claimed 200 MiB.
  Bytes frame = {0x04, 0x22, 0x4D, 0x18, 0x60, 0x40, 0x82};
  for (int block = 0; block < 16; ++block) {
    const Bytes head = {0x00, 0x00, 0x01, 0x80};
    frame.insert(frame.end(), head.begin(), head.end());
    frame.insert(frame.end(), 64 * 1024, 0);
  }
  le(frame, 0, 4);  // EndMark
  const std::string file = write_file("lz4_lie.mcap", mcap_with_chunk("lz4", 200u << 20, frame));
  const auto [error, largest] = strict_read(file);
  EXPECT_NE(error.find("lz4 frame holds 1048576 bytes, uncompressed_size says 209715200"), std::string::npos)
      << error;
  EXPECT_LT(largest, 8u << 20) << "claimed 200 MiB, allocated " << largest;
}

TEST(BagBounds, UncompressedChunkMustHoldExactlyItsSize) {
  const std::string file = write_file("none_gib.mcap", mcap_with_chunk("", kGiB, Bytes(9, 0)));
  const auto [error, largest] = strict_read(file);
  EXPECT_NE(
      error.find(": Chunk (none, 9 bytes): uncompressed chunk of 9 bytes but uncompressed_size 1073741824"),
      std::string::npos)
      << error;
  EXPECT_LT(largest, 64u * 1024);
}

TEST(BagBounds, ARecordLengthPastTheFileIsRefusedWithoutAllocatingIt) {
  // The Chunk record's content length (bytes 30-37) set to 2^62: past the end of a 130-byte file.
  Bytes f = mcap_with_chunk("zstd", 9000, kZstdNineThousandZeros);
  for (int i = 0; i < 8; ++i) f[kChunkAt + 1 + i] = i == 7 ? 0x40 : 0;
  const auto [error, largest] = strict_read(write_file("record_len.mcap", f));
  EXPECT_NE(error.find("byte 29: Chunk record of 4611686018427387904 bytes extends past the end of the file"),
            std::string::npos)
      << error;
  EXPECT_LT(largest, 64u * 1024);
}

}  // namespace
}  // namespace rehab::bag
