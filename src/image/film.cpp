#include "image/film.h"

#include <mutex>
#include <stdexcept>
#include <utility>

#include "image/quantize.h"

namespace sfft {

// Hands the bands' 8-bit rows to a sink in image order: a band done before those above it
// keeps its rows until theirs are out.
class Film::RowsInOrder {
  public:
    RowsInOrder(const ByteRowSink& sink, int bands) : sink_(sink), waiting_(bands) {}

    void Done(int band, std::vector<unsigned char> bytes, int firstRow, int count) {
        std::lock_guard<std::mutex> lock(mutex_);
        waiting_[band] = {std::move(bytes), firstRow, count, true};
        for (; next_ < waiting_.size() && waiting_[next_].done; ++next_) {
            Rows& rows = waiting_[next_];
            sink_(rows.bytes.data(), rows.firstRow, rows.count);
            rows.bytes = std::vector<unsigned char>();  // released, not just emptied
        }
    }

  private:
    struct Rows {
        std::vector<unsigned char> bytes;
        int firstRow = 0, count = 0;
        bool done = false;
    };
    const ByteRowSink& sink_;
    std::mutex mutex_;
    std::vector<Rows> waiting_;
    size_t next_ = 0;
};

double FilmLayout::Bytes() const {
    const double pixels = static_cast<double>(width) * rows;
    return pixels * (bytePixels ? 3.0 : 3.0 * sizeof(float)) +
           pixels * sizeof(float) * ((raw ? 3.0 : 0.0) + (mask ? 1.0 : 0.0));
}

Film::Film(const FilmLayout& layout, int bands, const ByteRowSink& sink)
    : layout_(layout), bandNonFinite_(static_cast<size_t>(bands)) {
    const size_t pixels = static_cast<size_t>(layout.width) * layout.rows;
    if (!layout.bytePixels) {
        pictures_.image.pixels.resize(pixels * 3);
        pictures_.image.width = layout.width;
        pictures_.image.height = layout.rows;
    } else {
        if (!sink) pictures_.bytes.pixels.resize(pixels * 3);
        pictures_.bytes.width = layout.width;
        pictures_.bytes.height = layout.rows;
    }
    if (layout.raw) {
        pictures_.raw.pixels.resize(pixels * 3);
        pictures_.raw.width = layout.width;
        pictures_.raw.height = layout.rows;
    }
    if (layout.mask) pictures_.mask.resize(pixels);
    if (layout.bytePixels && sink) ordered_ = std::make_unique<RowsInOrder>(sink, bands);
}

Film::~Film() = default;

Film::Band::Band(Film& film, int index, int top, int bottom)
    : film_(film),
      layout_(film.layout_),
      index_(index),
      top_(top),
      bottom_(bottom),
      bytes_(film.ordered_ ? static_cast<size_t>(bottom - top) * layout_.width * 3 : 0) {}

float* Film::Band::Colours(int y, float* scratch) const {
    if (layout_.bytePixels || !Keeps(y)) return scratch;
    return &film_.pictures_.image.pixels[Pixel(0, y) * 3];
}

void Film::Band::SetRaw(int x, int y, float r, float g, float b) {
    float* raw = &film_.pictures_.raw.pixels[Pixel(x, y) * 3];
    raw[0] = r;
    raw[1] = g;
    raw[2] = b;
}

void Film::Band::SetMask(int x, int y, float missed) {
    film_.pictures_.mask[Pixel(x, y)] = missed;
}

void Film::Band::RowDone(int y, const float* colours) {
    nonFinite_.Add(FindNonFinitePixels(colours, layout_.width, y, 1));
    if (!layout_.bytePixels) return;
    unsigned char* out = film_.ordered_ ? &bytes_[static_cast<size_t>(y - top_) * layout_.width * 3]
                                        : &film_.pictures_.bytes.pixels[Pixel(0, y) * 3];
    QuantizeBytes(colours, static_cast<size_t>(layout_.width) * 3, out);
}

void Film::BandDone(Band&& band) {
    bandNonFinite_[band.index_] = band.nonFinite_;
    if (ordered_)
        ordered_->Done(band.index_, std::move(band.bytes_), band.top_, band.bottom_ - band.top_);
}

FilmPictures Film::TakePictures() {
    for (const NonFinitePixels& bad : bandNonFinite_) pictures_.nonFinite.Add(bad);  // in order
    return std::move(pictures_);
}

}  // namespace sfft
