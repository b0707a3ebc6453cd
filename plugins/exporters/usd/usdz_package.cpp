#include "usdz_package.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>

#include <zlib.h>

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

/// The zip CRC-32 of `data` (zlib's: several times the speed of a byte-wise table).
std::uint32_t crc32Of(std::string_view data) {
  uLong crc = crc32(0L, Z_NULL, 0);
  for (std::size_t done = 0; done < data.size();) {  // zlib takes at most 4 GiB a call
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(data.size() - done, 1u << 30));
    crc = crc32(crc, reinterpret_cast<const Bytef*>(data.data() + done), chunk);
    done += chunk;
  }
  return static_cast<std::uint32_t>(crc);
}

void writeUsdz(const std::string& path, const std::vector<std::pair<std::string, std::string_view>>& files) {
  // Written as it is made: each file's header, then its data straight from the caller's
  // string (a layer can be a hundred megabytes), then the central directory.
  AtomicFile f(path);
  std::ostream& out = f.stream();
  std::size_t written = 0;
  std::string central;
  for (const auto& [name, data] : files) {
    if (data.size() > 0xFFFFFFF0u) throw DataError(path, "a layer of more than 4 GiB needs zip64, which this writer does not do");
    const std::uint32_t crc = crc32Of(data);
    const auto offset = static_cast<std::uint32_t>(written);
    // Pad with an extra field so that the data begins on a 64-byte boundary.
    const std::size_t header = 30 + name.size() + 4;
    const std::size_t pad = (64 - (written + header) % 64) % 64;
    std::string local;
    put32(local, 0x04034b50);
    put16(local, 20);  // version needed
    put16(local, 0);   // flags
    put16(local, 0);   // stored
    put16(local, 0);   // time
    put16(local, kDosDate);
    put32(local, crc);
    put32(local, static_cast<std::uint32_t>(data.size()));
    put32(local, static_cast<std::uint32_t>(data.size()));
    put16(local, static_cast<std::uint32_t>(name.size()));
    put16(local, static_cast<std::uint32_t>(4 + pad));
    local += name;
    put16(local, 0x1986);  // the padding field's id, as Pixar's own writer uses
    put16(local, static_cast<std::uint32_t>(pad));
    local.append(pad, '\0');
    out.write(local.data(), static_cast<std::streamsize>(local.size()));
    out.write(data.data(), static_cast<std::streamsize>(data.size()));
    written += local.size() + data.size();
    put32(central, 0x02014b50);
    put16(central, 20);
    put16(central, 20);
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put16(central, kDosDate);
    put32(central, crc);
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
  const auto cd_offset = static_cast<std::uint32_t>(written);
  std::string end = central;
  put32(end, 0x06054b50);
  put16(end, 0);
  put16(end, 0);
  put16(end, static_cast<std::uint32_t>(files.size()));
  put16(end, static_cast<std::uint32_t>(files.size()));
  put32(end, static_cast<std::uint32_t>(central.size()));
  put32(end, cd_offset);
  put16(end, 0);
  out.write(end.data(), static_cast<std::streamsize>(end.size()));
  f.commit();
}

}  // namespace semesh::usd
