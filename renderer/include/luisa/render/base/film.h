//===- film.h - the image being rendered ------------------------*- C++ -*-===//
//
// Mitsuba's `hdrfilm`: a size, an optional crop window, a pixel format and a
// reconstruction filter. The device scene accumulates into it; the host
// reads it back as named float channels (RenderResult).
//
//===----------------------------------------------------------------------===//

#pragma once

#include "luisa/render/base/filter.h"

#include <string>

namespace luisa::render {

class Film : public SceneNode {
public:
  Film(SceneLoader &loader, const Properties &props);

  [[nodiscard]] uint2 size() const noexcept { return _size; }
  [[nodiscard]] uint2 crop_offset() const noexcept { return _crop_offset; }
  [[nodiscard]] uint2 crop_size() const noexcept { return _crop_size; }
  [[nodiscard]] const Filter *filter() const noexcept { return _filter; }
  /// Whether the images written have an alpha channel (pixel_format rgba).
  [[nodiscard]] bool alpha() const noexcept { return _alpha; }
  /// --resolution: a new size, the crop window scaled with it.
  void set_size(uint2 size);

private:
  uint2 _size;
  uint2 _crop_offset;
  uint2 _crop_size;
  const Filter *_filter = nullptr;
  bool _alpha = false;
};

} // namespace luisa::render
