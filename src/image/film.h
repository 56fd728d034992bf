// Where a render's resolved pixels go: the picture (float, or quantised to 8 bits as each row is
// done), the background mask and the raw corner image, for a window of rows; or, for a file
// written while the rest renders, 8-bit rows handed on in image order.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "image/image.h"

namespace sfft {

// Takes `count` rows of 8-bit RGB pixels, the first of them row `firstRow` (0 at the top).
using ByteRowSink = std::function<void(const unsigned char* rgb, int firstRow, int count)>;

// What a film keeps: rows [firstRow, firstRow + rows) of an image `width` pixels wide.
struct FilmLayout {
    int width = 0;
    int firstRow = 0, rows = 0;
    bool bytePixels = false;  // the picture quantised to 8 bits (QuantizeBytes), no floats kept
    bool raw = false;         // each pixel's bottom-right corner sample, unfiltered
    bool mask = false;        // per pixel, the share of its samples that missed every object

    // The bytes the film's pictures take.
    double Bytes() const;
};

// A render's pictures, of the rows its film kept.
struct FilmPictures {
    Image image;                // empty with bytePixels
    ByteImage bytes;            // with bytePixels, unless the rows went to a sink
    Image raw;                  // with FilmLayout::raw
    std::vector<float> mask;    // with FilmLayout::mask
    NonFinitePixels nonFinite;  // a NaN or infinity in any kept pixel
};

// The rows are written by bands (runs of rows), each by one thread, several bands at once. With
// bytePixels and a sink, each band's 8-bit rows go to the sink once the bands above it have gone
// (from the bands' threads, one call at a time), and no picture is kept.
class Film {
  public:
    // Allocates the pictures (std::bad_alloc when they do not fit) of an image `bands` bands
    // high. The sink, used with bytePixels only, must outlive the film.
    Film(const FilmLayout& layout, int bands, const ByteRowSink& sink = {});
    ~Film();
    Film(const Film&) = delete;
    Film& operator=(const Film&) = delete;

    // The rows of one band, as its thread resolves them.
    class Band {
      public:
        // Whether image row y is one the film keeps.
        bool Keeps(int y) const {
            return y >= layout_.firstRow && y < layout_.firstRow + layout_.rows;
        }
        // Where row y's colours (width RGB floats) are resolved: the picture's row itself, or
        // `scratch` for a row that is quantised or not kept.
        float* Colours(int y, float* scratch) const;
        // Of a kept row.
        void SetRaw(int x, int y, float r, float g, float b);
        void SetMask(int x, int y, float missed);
        // Kept row y's colours are final: checked for non-finite values, quantised.
        void RowDone(int y, const float* colours);

      private:
        friend class Film;
        Band(Film& film, int index, int top, int bottom);
        size_t Pixel(int x, int y) const {
            return static_cast<size_t>(y - layout_.firstRow) * layout_.width + x;
        }

        Film& film_;
        const FilmLayout& layout_;
        int index_, top_, bottom_;
        std::vector<unsigned char> bytes_;  // the band's 8-bit rows, for the sink
        NonFinitePixels nonFinite_;
    };

    // Band `index`, image rows [top, bottom).
    Band StartBand(int index, int top, int bottom) { return Band(*this, index, top, bottom); }
    void BandDone(Band&& band);
    // The pictures, once every band is done.
    FilmPictures TakePictures();

  private:
    class RowsInOrder;

    FilmLayout layout_;
    FilmPictures pictures_;
    std::vector<NonFinitePixels> bandNonFinite_;
    std::unique_ptr<RowsInOrder> ordered_;
};

}  // namespace sfft
