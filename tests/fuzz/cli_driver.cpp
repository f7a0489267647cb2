// scripts/fuzz's driver: needlebench's command line (cli::main with the binary's registry, app/)
// run once per request in one process, because starting the binary costs ~0.4 s of CPU (its 265
// shared libraries' relocations) and a fuzz case only milliseconds. One request per stdin line,
//   {"argv_hex": ["<hex of each argument>", ...], "stdout": PATH, "stderr": PATH}
// (arguments in hex: they may hold any bytes); the command's stdout and stderr go to the two
// files, and the driver answers on its own stdout with one line {"rc": EXIT_STATUS}. A crash or
// a hang ends the driver: scripts/fuzz re-runs that case with the real binary, which is also
// used to cross-check a sample of cases.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "registry.hpp"

namespace {

std::string unhex(const std::string& hex) {
  std::string out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

// Points fd at `path` (created, truncated) until destroyed.
class Redirect {
 public:
  Redirect(int fd, const std::string& path) : fd_(fd), saved_(::dup(fd)) {
    const int file = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    ::dup2(file, fd);
    ::close(file);
  }
  ~Redirect() {
    ::dup2(saved_, fd_);
    ::close(saved_);
  }
  Redirect(const Redirect&) = delete;
  Redirect& operator=(const Redirect&) = delete;

 private:
  int fd_;
  int saved_;
};

}  // namespace

int main() {
  const needlebench::execution::ExecutorRegistry registry = needlebench::app::makeRegistry();
  std::string line;
  while (std::getline(std::cin, line)) {
    const nlohmann::json request = nlohmann::json::parse(line);
    std::vector<std::string> args;
    for (const auto& a : request.at("argv_hex")) args.push_back(unhex(a.get<std::string>()));
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int rc = 0;
    {
      std::fflush(stdout);
      std::cout.flush();
      Redirect out(STDOUT_FILENO, request.at("stdout").get<std::string>());
      Redirect err(STDERR_FILENO, request.at("stderr").get<std::string>());
      rc = needlebench::cli::main(static_cast<int>(args.size()), argv.data(), registry);
      std::cout.flush();
      std::cerr.flush();
      std::fflush(stdout);
      std::fflush(stderr);
    }
    std::cout << nlohmann::json{{"rc", rc}}.dump() << std::endl;
  }
  return 0;
}
