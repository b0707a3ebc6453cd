#include "semesh/host/map_io.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include <boost/crc.hpp>
#include <boost/filesystem.hpp>

#include "semesh/errors.hpp"
#include "semesh/util/atomic_file.hpp"

namespace semesh {

namespace {

namespace fs = boost::filesystem;

constexpr char kMagic[8] = {'S', 'E', 'M', 'E', 'S', 'H', 'M', 'P'};
constexpr char kTrailer[8] = {'S', 'M', 'A', 'P', 'E', 'N', 'D', '\0'};
constexpr std::size_t kVoxelBytes = 32;
constexpr std::size_t kBlockRecordBytes = 12 + SemanticMap::Block::kVoxels * kVoxelBytes + 4;
constexpr std::uint32_t kMaxText = 1 << 16;

std::uint32_t crc32(const void* data, std::size_t n) {
  boost::crc_32_type c;
  c.process_bytes(data, n);
  return c.checksum();
}

/// Little-endian writer into a byte buffer.
class Out {
 public:
  template <typename T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes_.append(reinterpret_cast<const char*>(b), sizeof(T));  // x86 and ARM are little-endian
  }
  void text(const std::string& s) {
    put(static_cast<std::uint32_t>(s.size()));
    bytes_ += s;
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

/// Bounds-checked little-endian reader; every failure names the file and the offset.
class In {
 public:
  In(const std::string& bytes, const std::string& name) : b_(bytes), name_(name) {}
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string text(const char* what) {
    const auto n = get<std::uint32_t>(what);
    if (n > kMaxText) fail(std::string(what) + " claims " + std::to_string(n) + " bytes: the header is corrupted");
    need(n, what);
    std::string s = b_.substr(at_, n);
    at_ += n;
    return s;
  }
  void need(std::size_t n, const std::string& what) const {
    if (b_.size() - at_ < n) fail("ends at byte " + std::to_string(b_.size()) + " inside " + what + ": the file is truncated");
  }
  [[noreturn]] void fail(const std::string& message) const { throw DataError(name_, message); }
  std::size_t at() const { return at_; }
  std::size_t left() const { return b_.size() - at_; }
  const char* data() const { return b_.data(); }

 private:
  const std::string& b_;
  std::string name_;
  std::size_t at_ = 0;
};

void putVoxel(Out& o, const SemanticVoxel& v) {
  o.put(v.sdf);
  o.put(v.weight);
  o.put(v.label);
  o.put(v.instance);
  for (auto l : v.hist_label) o.put(l);
  for (auto c : v.hist_count) o.put(c);
  o.put(v.s_sem);
  o.put(v.s_geom);
}

void getVoxel(In& in, SemanticVoxel& v) {
  v.sdf = in.get<float>("a voxel");
  v.weight = in.get<float>("a voxel");
  v.label = in.get<std::uint16_t>("a voxel");
  v.instance = in.get<std::uint16_t>("a voxel");
  for (auto& l : v.hist_label) l = in.get<std::uint16_t>("a voxel");
  for (auto& c : v.hist_count) c = in.get<std::uint16_t>("a voxel");
  v.s_sem = in.get<std::uint16_t>("a voxel");
  v.s_geom = in.get<std::uint16_t>("a voxel");
}

std::string blockName(std::uint64_t k, std::uint64_t n, const BlockIndex& b) {
  return "block " + std::to_string(k + 1) + " of " + std::to_string(n) + " (index " + std::to_string(b.x()) + ", " + std::to_string(b.y()) +
         ", " + std::to_string(b.z()) + ")";
}

std::vector<BlockIndex> sortedBlocks(const SemanticMap& map) {
  std::vector<BlockIndex> keys = map.blockIndices();
  std::sort(keys.begin(), keys.end(), [](const BlockIndex& a, const BlockIndex& b) {
    return a.x() != b.x() ? a.x() < b.x() : (a.y() != b.y() ? a.y() < b.y() : a.z() < b.z());
  });
  return keys;
}

}  // namespace

void saveMap(const SemanticMap& map, const MapFileInfo& info, const std::string& path) {
  static_assert(sizeof(SemanticVoxel) == kVoxelBytes, "the map format stores 32-byte voxels");
  const std::vector<BlockIndex> coarse = sortedBlocks(map);
  // The finer level's blocks follow the coarse ones (format 2); a map without one is
  // written as format 1, which older builds read.
  const std::vector<BlockIndex> fine = map.fine() ? sortedBlocks(*map.fine()) : std::vector<BlockIndex>{};
  const bool levels = map.fine() != nullptr;
  Out header;
  header.bytes().append(kMagic, sizeof(kMagic));
  header.put(levels ? kMapFormatVersion : std::uint32_t{1});
  header.put(map.voxelSize());
  header.put(static_cast<std::uint32_t>(SemanticMap::kBlockEdge));
  header.put(static_cast<std::uint32_t>(kVoxelBytes));
  header.put(static_cast<std::uint64_t>(coarse.size()));
  if (levels) header.put(static_cast<std::uint64_t>(fine.size()));
  header.put(info.scans);
  header.text(info.classes);
  header.text(info.written_by);
  header.put(crc32(header.bytes().data(), header.bytes().size()));

  const fs::path target(path);
  boost::system::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  AtomicFile file(path);  // the last good map survives a failed or interrupted save
  std::ostream& out = file.stream();
  out.write(header.bytes().data(), static_cast<std::streamsize>(header.bytes().size()));
  boost::crc_32_type all;
  auto writeBlocks = [&](const SemanticMap& level, const std::vector<BlockIndex>& keys) {
    for (const BlockIndex& k : keys) {
      Out rec;
      rec.put(static_cast<std::int32_t>(k.x()));
      rec.put(static_cast<std::int32_t>(k.y()));
      rec.put(static_cast<std::int32_t>(k.z()));
      for (const SemanticVoxel& v : level.find(k)->voxels) putVoxel(rec, v);
      const std::uint32_t c = crc32(rec.bytes().data(), rec.bytes().size());
      rec.put(c);
      all.process_bytes(&c, sizeof(c));
      out.write(rec.bytes().data(), static_cast<std::streamsize>(rec.bytes().size()));
    }
  };
  writeBlocks(map, coarse);
  if (levels) writeBlocks(*map.fine(), fine);
  Out trailer;
  trailer.bytes().append(kTrailer, sizeof(kTrailer));
  trailer.put(static_cast<std::uint64_t>(coarse.size() + fine.size()));
  trailer.put(static_cast<std::uint32_t>(all.checksum()));
  out.write(trailer.bytes().data(), static_cast<std::streamsize>(trailer.bytes().size()));
  file.commit();
}

SemanticMap parseMap(const std::string& bytes, const std::string& name, MapFileInfo* info_out) {
  In in(bytes, name);
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    in.fail("is not a semesh map file (it does not start with SEMESHMP)");
  in.need(sizeof(kMagic), "the header");
  for (std::size_t i = 0; i < sizeof(kMagic); ++i) in.get<char>("the header");
  const auto version = in.get<std::uint32_t>("the header");
  if (version < 1 || version > kMapFormatVersion)
    in.fail("is map format version " + std::to_string(version) + "; this semesh reads versions 1 to " + std::to_string(kMapFormatVersion));
  MapFileInfo info;
  info.voxel_size = in.get<double>("the header");
  const auto edge = in.get<std::uint32_t>("the header");
  const auto voxel_bytes = in.get<std::uint32_t>("the header");
  info.blocks = in.get<std::uint64_t>("the header");
  if (version >= 2) info.fine_blocks = in.get<std::uint64_t>("the header");
  info.scans = in.get<std::uint64_t>("the header");
  info.classes = in.text("the header");
  info.written_by = in.text("the header");
  const std::size_t header_end = in.at();
  const auto header_crc = in.get<std::uint32_t>("the header");
  if (crc32(bytes.data(), header_end) != header_crc) in.fail("its header fails its checksum: the file is corrupted");
  if (edge != static_cast<std::uint32_t>(SemanticMap::kBlockEdge) || voxel_bytes != kVoxelBytes)
    in.fail("holds blocks of " + std::to_string(edge) + "^3 voxels of " + std::to_string(voxel_bytes) + " bytes; this semesh uses " +
            std::to_string(SemanticMap::kBlockEdge) + "^3 of " + std::to_string(kVoxelBytes));
  if (!(info.voxel_size > 0) || !(info.voxel_size < 1e3)) in.fail("has an impossible voxel size " + std::to_string(info.voxel_size));
  const std::uint64_t records = info.blocks + info.fine_blocks;
  const std::size_t expected = records * kBlockRecordBytes;
  if (info.blocks > in.left() / kBlockRecordBytes || records > in.left() / kBlockRecordBytes) {
    const std::uint64_t whole = in.left() / kBlockRecordBytes;
    in.fail("is truncated: its header announces " + std::to_string(records) + " blocks, the file holds " + std::to_string(whole) +
            " whole ones (" + std::to_string(bytes.size()) + " bytes, " + std::to_string(header_end + 4 + expected + 20) + " expected)");
  }
  SemanticMap map(info.voxel_size);
  if (version >= 2) map.enableFine();
  boost::crc_32_type all;
  for (std::uint64_t k = 0; k < records; ++k) {
    const bool fine = k >= info.blocks;
    SemanticMap& level = fine ? *map.fine() : map;
    const std::size_t start = in.at();
    const std::int32_t bx = in.get<std::int32_t>("a block");  // one by one: argument order is unspecified
    const std::int32_t by = in.get<std::int32_t>("a block");
    const std::int32_t bz = in.get<std::int32_t>("a block");
    const BlockIndex b(bx, by, bz);
    const std::string which = (fine ? "fine-level " : "") + blockName(k, records, b);
    if (level.find(b)) in.fail(which + " appears twice: the file is corrupted");
    SemanticMap::Block& block = level.allocate(b);
    for (SemanticVoxel& v : block.voxels) getVoxel(in, v);
    const std::size_t end = in.at();
    const auto c = in.get<std::uint32_t>("a block");
    if (crc32(bytes.data() + start, end - start) != c) in.fail(which + " fails its checksum: the file is corrupted");
    all.process_bytes(&c, sizeof(c));
  }
  in.need(sizeof(kTrailer) + 12, "the trailer");
  if (std::memcmp(bytes.data() + in.at(), kTrailer, sizeof(kTrailer)) != 0) in.fail("has no trailer after its last block: the file is corrupted");
  for (std::size_t i = 0; i < sizeof(kTrailer); ++i) in.get<char>("the trailer");
  const auto count = in.get<std::uint64_t>("the trailer");
  const auto sum = in.get<std::uint32_t>("the trailer");
  if (count != records || sum != all.checksum()) in.fail("its trailer does not match its blocks: the file is corrupted");
  if (in.left() != 0) in.fail("has " + std::to_string(in.left()) + " bytes after its trailer: the file is corrupted");
  if (info_out) *info_out = info;
  return map;
}

SemanticMap loadMap(const std::string& path, MapFileInfo* info) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot be opened (no such file, or no permission)");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parseMap(ss.str(), path, info);
}

}  // namespace semesh
