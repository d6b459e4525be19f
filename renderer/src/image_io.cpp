//===- image_io.cpp - EXR through OpenEXR, PNG through stb ---------------===//

#include "luisa/render/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <stb_image.h>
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

namespace {

/// EXR channels in the conventional order: R, G, B, A first, then the rest
/// as the file lists them (alphabetically).
std::vector<std::string> ordered_channels(const Imf::ChannelList &list) {
  std::vector<std::string> names, ordered;
  for (auto it = list.begin(); it != list.end(); ++it)
    names.emplace_back(it.name());
  for (const char *first : {"R", "G", "B", "A", "Y"})
    if (std::find(names.begin(), names.end(), first) != names.end())
      ordered.emplace_back(first);
  for (const std::string &n : names)
    if (std::find(ordered.begin(), ordered.end(), n) == ordered.end())
      ordered.push_back(n);
  return ordered;
}

ImageData load_exr_image(const std::filesystem::path &path) {
  Imf::InputFile file(path.c_str());
  Imath::Box2i window = file.header().dataWindow();
  int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
  if (width <= 0 || height <= 0 || size_t(width) * height > (size_t(1) << 30))
    throw std::runtime_error("bad data window");
  ImageData image;
  image.size = uint2{uint(width), uint(height)};
  image.channels = ordered_channels(file.header().channels());
  size_t c = image.channels.size();
  if (c == 0)
    throw std::runtime_error("the file has no channels");
  image.pixels.assign(size_t(width) * height * c, 0.f);
  Imf::FrameBuffer frame;
  char *base = reinterpret_cast<char *>(image.pixels.data()) -
               (window.min.x + ptrdiff_t(window.min.y) * width) * ptrdiff_t(c * sizeof(float));
  for (size_t k = 0; k < c; ++k)
    frame.insert(image.channels[k].c_str(),
                 Imf::Slice(Imf::FLOAT, base + k * sizeof(float), c * sizeof(float),
                            c * sizeof(float) * width));
  file.setFrameBuffer(frame);
  file.readPixels(window.min.y, window.max.y);
  return image;
}

} // namespace

ImageData load_image(const std::filesystem::path &path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path.string() + ": no such image file");
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension == ".exr") {
    try {
      return load_exr_image(path);
    } catch (const std::exception &e) {
      throw std::runtime_error(path.string() + ": cannot read the EXR image: " + e.what());
    }
  }
  int width = 0, height = 0, channels = 0;
  ImageData image;
  if (stbi_is_hdr(path.c_str())) {
    float *data = stbi_loadf(path.c_str(), &width, &height, &channels, 0);
    if (!data)
      throw std::runtime_error(path.string() + ": cannot read the image: " + stbi_failure_reason());
    image.pixels.assign(data, data + size_t(width) * height * channels);
    stbi_image_free(data);
  } else if (stbi_is_16_bit(path.c_str())) {
    stbi_us *data = stbi_load_16(path.c_str(), &width, &height, &channels, 0);
    if (!data)
      throw std::runtime_error(path.string() + ": cannot read the image: " + stbi_failure_reason());
    image.pixels.resize(size_t(width) * height * channels);
    for (size_t i = 0; i < image.pixels.size(); ++i)
      image.pixels[i] = data[i] / 65535.f;
    stbi_image_free(data);
    image.srgb = true;
  } else {
    stbi_uc *data = stbi_load(path.c_str(), &width, &height, &channels, 0);
    if (!data)
      throw std::runtime_error(path.string() + ": cannot read the image: " + stbi_failure_reason());
    image.pixels.resize(size_t(width) * height * channels);
    for (size_t i = 0; i < image.pixels.size(); ++i)
      image.pixels[i] = data[i] / 255.f;
    stbi_image_free(data);
    image.srgb = true;
  }
  image.size = uint2{uint(width), uint(height)};
  static const char *names[4][4] = {{"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  for (int k = 0; k < channels; ++k)
    image.channels.emplace_back(names[channels - 1][k]);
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
