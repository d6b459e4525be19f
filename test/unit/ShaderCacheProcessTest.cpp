//===- ShaderCacheProcessTest.cpp - processes sharing a shader cache ------===//
//
// Two processes compile the same kernel at the same moment into one empty
// cache directory: both succeed with correct results, the directory ends up
// with one complete entry and no temporary file, and a third process loads
// the kernel from it. On every backend this build has (one without a device
// here is skipped): cpu object code, OpenCL program binaries, Vulkan pipeline
// caches.
//
//===----------------------------------------------------------------------===//

#include <luisa/runtime/context.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <fcntl.h>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern char **environ;

namespace {

namespace fs = std::filesystem;

struct Worker {
  pid_t pid = -1;
  fs::path output;
};

Worker spawn_worker(const std::string &backend, const fs::path &cache,
                    const fs::path &barrier, size_t count, const fs::path &output) {
  std::vector<std::string> environment;
  for (char **e = environ; *e; ++e)
    if (!std::string_view{*e}.starts_with("LUISA_CACHE_DIR=") &&
        !std::string_view{*e}.starts_with("POCL_CACHE_DIR="))
      environment.emplace_back(*e);
  environment.push_back("LUISA_CACHE_DIR=" + cache.string());
  std::vector<char *> envp;
  for (auto &e : environment)
    envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string program = LUISA_CACHE_WORKER, count_text = std::to_string(count),
              barrier_text = barrier.string();
  std::vector<char *> argv{program.data(), const_cast<char *>(backend.c_str()),
                           barrier_text.data(), count_text.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, output.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  Worker worker{-1, output};
  int status = posix_spawn(&worker.pid, program.c_str(), &actions, nullptr,
                           argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  EXPECT_EQ(status, 0) << "cannot start " << program;
  return worker;
}

/// The worker's exit code (-1 when it did not exit normally).
int wait_for(const Worker &worker) {
  int status = 0;
  if (worker.pid < 0 || waitpid(worker.pid, &status, 0) != worker.pid)
    return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_file(const fs::path &path) {
  std::ifstream in{path};
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class SharedShaderCache : public ::testing::TestWithParam<std::string> {};

} // namespace

TEST_P(SharedShaderCache, TwoProcessesCompileTheSameKernelAtOnce) {
  const std::string &backend = GetParam();
  auto installed = luisa::compute::Context::installed_backends();
  if (std::find(installed.begin(), installed.end(), backend) == installed.end())
    GTEST_SKIP() << "SKIPPED: backend " << backend << " is not built into this program";
  fs::path root = fs::temp_directory_path() /
                  ("luisa-shared-cache-" + backend + "-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::path cache = root / "cache", barrier = root / "barrier";
  fs::create_directories(barrier);

  Worker first = spawn_worker(backend, cache, barrier, 2, root / "first.txt");
  Worker second = spawn_worker(backend, cache, barrier, 2, root / "second.txt");
  int first_code = wait_for(first), second_code = wait_for(second);
  if (first_code == 77 && second_code == 77) {
    fs::remove_all(root);
    GTEST_SKIP() << "SKIPPED: backend " << backend << " has no device here";
  }
  ASSERT_EQ(first_code, 0) << read_file(first.output);
  ASSERT_EQ(second_code, 0) << read_file(second.output);
  EXPECT_NE(read_file(first.output).find("corrupted=0"), std::string::npos);
  EXPECT_NE(read_file(second.output).find("corrupted=0"), std::string::npos);

  // One complete entry (both wrote the same key), nothing half-written.
  size_t entries = 0;
  for (const auto &item : fs::directory_iterator(cache / backend)) {
    std::string name = item.path().filename().string();
    EXPECT_TRUE(name.ends_with(".bin")) << "left behind: " << name;
    entries += name.ends_with(".bin");
  }
  EXPECT_EQ(entries, 1u);

  fs::remove_all(barrier);
  fs::create_directories(barrier);
  Worker third = spawn_worker(backend, cache, barrier, 1, root / "third.txt");
  ASSERT_EQ(wait_for(third), 0) << read_file(third.output);
  EXPECT_NE(read_file(third.output).find("loaded=1 corrupted=0"), std::string::npos)
      << read_file(third.output);
  fs::remove_all(root);
}

INSTANTIATE_TEST_SUITE_P(Backends, SharedShaderCache,
                         ::testing::Values("cpu", "opencl", "vulkan"),
                         [](const auto &info) { return info.param; });
