#pragma once
// A text file assembled from pieces in file order, whose long arrays are formatted on
// several threads. The USD layer is mostly number arrays (points, normals, indices,
// scores); formatted on one thread they were the last 0.3-0.4 s of a demo run, one core busy.
// Each array is cut into chunks of consecutive items and every chunk is formatted by
// itself, so the text is the same bytes whatever the thread count.
#include <algorithm>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace semesh::usd {

class LayerText {
 public:
  /// Items per chunk: large enough that a chunk's task costs far more than its scheduling.
  static constexpr std::size_t kChunkItems = 16384;

  /// Appends fixed text.
  LayerText& operator+=(const std::string& text) {
    if (pieces_.empty() || pieces_.back().format) pieces_.emplace_back();
    pieces_.back().text += text;
    return *this;
  }

  /// Appends the items 0..count-1, item(out, k) appending item k (its separator included,
  /// as it would for a single pass). `item` is copied; what it refers to must stay valid
  /// until format() has run.
  template <class Item>
  void array(std::size_t count, Item item) {
    for (std::size_t begin = 0; begin < count; begin += kChunkItems) {
      const std::size_t end = std::min(count, begin + kChunkItems);
      Piece piece;
      piece.format = [item, begin, end](std::string& out) {
        for (std::size_t k = begin; k < end; ++k) item(out, k);
      };
      pieces_.push_back(std::move(piece));
    }
  }

  /// Formats every array chunk, side by side.
  void format() {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pieces_.size(), 1), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i)
        if (pieces_[i].format) pieces_[i].format(pieces_[i].text);
    });
  }

  void writeTo(std::ostream& out) const {
    for (const Piece& p : pieces_) out.write(p.text.data(), static_cast<std::streamsize>(p.text.size()));
  }

  std::string joined() const {
    std::size_t size = 0;
    for (const Piece& p : pieces_) size += p.text.size();
    std::string all;
    all.reserve(size);
    for (const Piece& p : pieces_) all += p.text;
    return all;
  }

 private:
  struct Piece {
    std::string text;
    std::function<void(std::string&)> format;  ///< empty for fixed text
  };
  std::vector<Piece> pieces_;
};

}  // namespace semesh::usd
