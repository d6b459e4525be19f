//===- luisa-opencl-build.cpp - build OpenCL C with clBuildProgram -------===//
//
//   luisa-opencl-build [--options "..."] <file.cl | ->
//
// Builds the source for the first OpenCL device (or the one whose
// "platform / device" name contains $LUISA_OPENCL_DEVICE) and prints the
// build log. The first line of a file written by `luisa-translate
// --luisa-to-opencl` ("// build options: ...") gives the options when
// --options is absent. Exit status: 0 built, 1 build errors or bad input,
// 77 no OpenCL device (lit treats the test as unsupported through a
// REQUIRES feature instead; the code is for scripts).
//
//===----------------------------------------------------------------------===//

#include <CL/cl.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string info(cl_platform_id platform, cl_platform_info what) {
  size_t size = 0;
  clGetPlatformInfo(platform, what, 0, nullptr, &size);
  std::string s(size, '\0');
  clGetPlatformInfo(platform, what, size, s.data(), nullptr);
  return s.c_str();
}

std::string info(cl_device_id device, cl_device_info what) {
  size_t size = 0;
  clGetDeviceInfo(device, what, 0, nullptr, &size);
  std::string s(size, '\0');
  clGetDeviceInfo(device, what, size, s.data(), nullptr);
  return s.c_str();
}

} // namespace

int main(int argc, char **argv) {
  std::string options, path;
  bool has_options = false;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--options" && i + 1 < argc) {
      options = argv[++i];
      has_options = true;
    } else if (path.empty()) {
      path = arg;
    } else {
      std::fprintf(stderr, "usage: luisa-opencl-build [--options \"...\"] <file.cl | ->\n");
      return 1;
    }
  }
  if (path.empty())
    path = "-";
  std::string source;
  if (path == "-") {
    source.assign(std::istreambuf_iterator<char>(std::cin), {});
  } else {
    std::ifstream file(path);
    if (!file) {
      std::fprintf(stderr, "luisa-opencl-build: cannot open '%s'\n", path.c_str());
      return 1;
    }
    source.assign(std::istreambuf_iterator<char>(file), {});
  }
  const std::string marker = "// build options: ";
  if (!has_options && source.rfind(marker, 0) == 0)
    options = source.substr(marker.size(), source.find('\n') - marker.size());

  cl_uint platform_count = 0;
  clGetPlatformIDs(0, nullptr, &platform_count);
  std::vector<cl_platform_id> platforms(platform_count);
  if (platform_count)
    clGetPlatformIDs(platform_count, platforms.data(), nullptr);
  const char *wanted = std::getenv("LUISA_OPENCL_DEVICE");
  cl_device_id chosen = nullptr;
  for (cl_platform_id platform : platforms) {
    cl_uint device_count = 0;
    clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 0, nullptr, &device_count);
    std::vector<cl_device_id> devices(device_count);
    if (device_count)
      clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, device_count, devices.data(), nullptr);
    for (cl_device_id device : devices) {
      std::string label = info(platform, CL_PLATFORM_NAME) + " / " + info(device, CL_DEVICE_NAME);
      if (!chosen && (!wanted || !*wanted || lower(label).find(lower(wanted)) != std::string::npos))
        chosen = device;
    }
  }
  if (!chosen) {
    std::fprintf(stderr, "luisa-opencl-build: no OpenCL device%s%s\n",
                 wanted && *wanted ? " matches " : "", wanted ? wanted : "");
    return 77;
  }
  cl_int error = CL_SUCCESS;
  cl_context context = clCreateContext(nullptr, 1, &chosen, nullptr, nullptr, &error);
  if (error != CL_SUCCESS) {
    std::fprintf(stderr, "luisa-opencl-build: clCreateContext failed (%d)\n", error);
    return 1;
  }
  const char *text = source.c_str();
  size_t length = source.size();
  cl_program program = clCreateProgramWithSource(context, 1, &text, &length, &error);
  cl_int status = clBuildProgram(program, 1, &chosen, options.c_str(), nullptr, nullptr);
  size_t log_size = 0;
  clGetProgramBuildInfo(program, chosen, CL_PROGRAM_BUILD_LOG, 0, nullptr, &log_size);
  std::string log(log_size, '\0');
  clGetProgramBuildInfo(program, chosen, CL_PROGRAM_BUILD_LOG, log_size, log.data(), nullptr);
  log = log.c_str();
  if (!log.empty())
    std::fprintf(stderr, "%s\n", log.c_str());
  int result = 0;
  if (status != CL_SUCCESS) {
    std::fprintf(stderr, "luisa-opencl-build: clBuildProgram failed (%d)\n", status);
    result = 1;
  } else {
    cl_uint kernels = 0;
    clCreateKernelsInProgram(program, 0, nullptr, &kernels);
    std::printf("built %u kernel%s with \"%s\"\n", kernels, kernels == 1 ? "" : "s",
                options.c_str());
  }
  clReleaseProgram(program);
  clReleaseContext(context);
  return result;
}
