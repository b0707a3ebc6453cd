#include "usdz_package.hpp"

#include <cstdint>
#include <fstream>

#include <boost/crc.hpp>

#include "semesh/errors.hpp"
#include "semesh/util/atomic_file.hpp"

namespace semesh::usd {

namespace {

void put16(std::string& b, std::uint32_t v) {
  b += static_cast<char>(v & 0xFF);
  b += static_cast<char>((v >> 8) & 0xFF);
}
void put32(std::string& b, std::uint32_t v) {
  put16(b, v & 0xFFFF);
  put16(b, v >> 16);
}

constexpr std::uint32_t kDosDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01: reproducible archives

}  // namespace

void writeUsdz(const std::string& path, const std::vector<std::pair<std::string, std::string>>& files) {
  std::string out, central;
  for (const auto& [name, data] : files) {
    if (data.size() > 0xFFFFFFF0u) throw DataError(path, "a layer of more than 4 GiB needs zip64, which this writer does not do");
    boost::crc_32_type crc;
    crc.process_bytes(data.data(), data.size());
    const auto offset = static_cast<std::uint32_t>(out.size());
    // Pad with an extra field so that the data begins on a 64-byte boundary.
    const std::size_t header = 30 + name.size() + 4;
    const std::size_t pad = (64 - (out.size() + header) % 64) % 64;
    std::string local;
    put32(local, 0x04034b50);
    put16(local, 20);  // version needed
    put16(local, 0);   // flags
    put16(local, 0);   // stored
    put16(local, 0);   // time
    put16(local, kDosDate);
    put32(local, crc.checksum());
    put32(local, static_cast<std::uint32_t>(data.size()));
    put32(local, static_cast<std::uint32_t>(data.size()));
    put16(local, static_cast<std::uint32_t>(name.size()));
    put16(local, static_cast<std::uint32_t>(4 + pad));
    local += name;
    put16(local, 0x1986);  // the padding field's id, as Pixar's own writer uses
    put16(local, static_cast<std::uint32_t>(pad));
    local.append(pad, '\0');
    out += local;
    out += data;
    put32(central, 0x02014b50);
    put16(central, 20);
    put16(central, 20);
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put16(central, kDosDate);
    put32(central, crc.checksum());
    put32(central, static_cast<std::uint32_t>(data.size()));
    put32(central, static_cast<std::uint32_t>(data.size()));
    put16(central, static_cast<std::uint32_t>(name.size()));
    put16(central, 0);  // extra
    put16(central, 0);  // comment
    put16(central, 0);  // disk
    put16(central, 0);  // internal attributes
    put32(central, 0);  // external attributes
    put32(central, offset);
    central += name;
  }
  const auto cd_offset = static_cast<std::uint32_t>(out.size());
  out += central;
  put32(out, 0x06054b50);
  put16(out, 0);
  put16(out, 0);
  put16(out, static_cast<std::uint32_t>(files.size()));
  put16(out, static_cast<std::uint32_t>(files.size()));
  put32(out, static_cast<std::uint32_t>(central.size()));
  put32(out, cd_offset);
  put16(out, 0);
  AtomicFile f(path);
  f.stream().write(out.data(), static_cast<std::streamsize>(out.size()));
  f.commit();
}

}  // namespace semesh::usd
