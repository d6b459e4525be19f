//===- hdrfilm.cpp - the high dynamic range film ------------------------------===//
//
// Mitsuba's `hdrfilm` (what every scene uses); its parameters are read by
// Film (base/plugins.cpp):
//
// | parameter | default | |
// |---|---|---|
// | width, height | 768, 576 | pixels |
// | crop_offset_x/_y, crop_width/_height | the whole film | the part rendered |
// | pixel_format | rgb | rgb or rgba |
// | component_format, file_format | float16, openexr | accepted; images are written as float32 EXR or PNG |
// | rfilter | gaussian | nested reconstruction filter |
//
//===----------------------------------------------------------------------===//

#include "luisa/render/base/film.h"
#include "luisa/render/base/scene.h"

namespace luisa::render {

class HdrFilm final : public Film {
public:
  using Film::Film;
};

} // namespace luisa::render

LUISA_RENDER_PLUGIN(FILM, "hdrfilm", luisa::render::HdrFilm)
