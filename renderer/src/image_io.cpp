//===- image_io.cpp - images read by OpenImageIO, written by OpenEXR and stb ===//

#include "luisa/render/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <OpenImageIO/imageio.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace luisa::render {

namespace {

void check_size(const std::filesystem::path &path, uint2 resolution,
                const std::vector<float4> &pixels) {
  if (resolution.x == 0 || resolution.y == 0 ||
      pixels.size() != size_t(resolution.x) * resolution.y)
    throw std::runtime_error(path.string() + ": " + std::to_string(pixels.size()) +
                             " pixels do not make a " + std::to_string(resolution.x) +
                             " x " + std::to_string(resolution.y) + " image");
}

} // namespace

float srgb_encode(float linear) noexcept {
  float x = std::clamp(linear, 0.f, 1.f);
  if (std::isnan(linear))
    x = 0.f;
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.f / 2.4f) - 0.055f;
}

void save_exr(const std::filesystem::path &path, uint2 resolution,
              const std::vector<float4> &pixels) {
  check_size(path, resolution, pixels);
  try {
    Imf::Header header(int(resolution.x), int(resolution.y));
    for (const char *c : {"R", "G", "B"})
      header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer frame;
    auto *base = reinterpret_cast<char *>(const_cast<float4 *>(pixels.data()));
    const size_t x_stride = sizeof(float4), y_stride = sizeof(float4) * resolution.x;
    frame.insert("R", Imf::Slice(Imf::FLOAT, base, x_stride, y_stride));
    frame.insert("G", Imf::Slice(Imf::FLOAT, base + sizeof(float), x_stride, y_stride));
    frame.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), x_stride, y_stride));
    file.setFrameBuffer(frame);
    file.writePixels(int(resolution.y));
  } catch (const std::exception &e) {
    throw std::runtime_error(path.string() + ": cannot write the EXR image: " + e.what());
  }
}

std::vector<float4> load_exr(const std::filesystem::path &path, uint2 &resolution) {
  try {
    Imf::InputFile file(path.c_str());
    Imath::Box2i window = file.header().dataWindow();
    int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
    resolution = uint2{uint(width), uint(height)};
    std::vector<float4> pixels(size_t(width) * height, float4{0.f, 0.f, 0.f, 1.f});
    Imf::FrameBuffer frame;
    char *base = reinterpret_cast<char *>(pixels.data()) -
                 (window.min.x + size_t(window.min.y) * width) * sizeof(float4);
    const size_t x_stride = sizeof(float4), y_stride = sizeof(float4) * width;
    frame.insert("R", Imf::Slice(Imf::FLOAT, base, x_stride, y_stride));
    frame.insert("G", Imf::Slice(Imf::FLOAT, base + sizeof(float), x_stride, y_stride));
    frame.insert("B", Imf::Slice(Imf::FLOAT, base + 2 * sizeof(float), x_stride, y_stride));
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    return pixels;
  } catch (const std::exception &e) {
    throw std::runtime_error(path.string() + ": cannot read the EXR image: " + e.what());
  }
}

int ImageData::channel(std::string_view name) const noexcept {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name)
      return static_cast<int>(i);
  return -1;
}

ImageData load_image(const std::filesystem::path &path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path.string() + ": no such image file");
  std::unique_ptr<OIIO::ImageInput> input = OIIO::ImageInput::open(path.string());
  if (!input)
    throw std::runtime_error(path.string() + ": cannot read the image: " + OIIO::geterror());
  const OIIO::ImageSpec &spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1 ||
      size_t(spec.width) * spec.height * spec.nchannels > (size_t(1) << 31))
    throw std::runtime_error(path.string() + ": unsupported image size or channel count");
  ImageData image;
  image.size = uint2{uint(spec.width), uint(spec.height)};
  for (int c = 0; c < spec.nchannels; ++c)
    image.channels.push_back(spec.channel_name(c));
  // Integer images (PNG, JPEG, 8- and 16-bit TIFF ...) are sRGB-encoded
  // unless the file says otherwise; float images are linear.
  bool integer = spec.format.basetype != OIIO::TypeDesc::FLOAT &&
                 spec.format.basetype != OIIO::TypeDesc::HALF &&
                 spec.format.basetype != OIIO::TypeDesc::DOUBLE;
  std::string colorspace = spec.get_string_attribute("oiio:ColorSpace");
  image.srgb = integer && colorspace != "Linear" && colorspace != "linear";
  image.pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
  // The data window's origin is the image's top left, as ours.
  if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
    throw std::runtime_error(path.string() + ": cannot read the image: " + input->geterror());
  input->close();
  // Conventional single- and two-channel names.
  if (image.channels.size() <= 2 && image.channel("R") < 0 && image.channel("Y") < 0)
    image.channels[0] = "Y";
  return image;
}

void save_exr(const std::filesystem::path &path, const ImageData &image) {
  size_t c = image.channels.size();
  if (c == 0 || image.size.x == 0 || image.size.y == 0 ||
      image.pixels.size() != size_t(image.size.x) * image.size.y * c)
    throw std::runtime_error(path.string() + ": the image's size does not match its pixels");
  try {
    Imf::Header header(int(image.size.x), int(image.size.y));
    for (const std::string &name : image.channels)
      header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(path.c_str(), header);
    Imf::FrameBuffer frame;
    auto *base = reinterpret_cast<char *>(const_cast<float *>(image.pixels.data()));
    for (size_t k = 0; k < c; ++k)
      frame.insert(image.channels[k].c_str(),
                   Imf::Slice(Imf::FLOAT, base + k * sizeof(float), c * sizeof(float),
                              c * sizeof(float) * image.size.x));
    file.setFrameBuffer(frame);
    file.writePixels(int(image.size.y));
  } catch (const std::exception &e) {
    throw std::runtime_error(path.string() + ": cannot write the EXR image: " + e.what());
  }
}

void save_png(const std::filesystem::path &path, uint2 resolution,
              const std::vector<float4> &pixels) {
  check_size(path, resolution, pixels);
  std::vector<unsigned char> bytes(pixels.size() * 3);
  for (size_t i = 0; i < pixels.size(); ++i)
    for (int c = 0; c < 3; ++c)
      bytes[i * 3 + c] = static_cast<unsigned char>(
          std::lround(srgb_encode(pixels[i][c]) * 255.f));
  if (!stbi_write_png(path.c_str(), int(resolution.x), int(resolution.y), 3,
                      bytes.data(), int(resolution.x) * 3))
    throw std::runtime_error(path.string() + ": cannot write the PNG image");
}

void save_image(const std::filesystem::path &path, uint2 resolution,
                const std::vector<float4> &pixels) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension == ".exr")
    save_exr(path, resolution, pixels);
  else if (extension == ".png")
    save_png(path, resolution, pixels);
  else
    throw std::runtime_error(path.string() +
                             ": unknown image format (use .exr or .png)");
}

} // namespace luisa::render
