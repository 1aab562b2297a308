#include "test_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

namespace riw::test {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TempDir::TempDir() {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  do {
    path_ = (base / ("riwtest_" + std::to_string(::getpid()) + "_" + std::to_string(rd()))).string();
  } while (std::filesystem::exists(path_));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

CommandResult runCli(const std::string& args) {
  TempDir tmp;
  const std::string cmd = std::string(RIW_CLI_PATH) + " " + args + " >" + tmp.file("out") + " 2>" + tmp.file("err");
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readFile(tmp.file("out"));
  r.err = readFile(tmp.file("err"));
  return r;
}

CommandResult runCliAndSignal(const std::string& args, const std::function<bool(const std::string&)>& ready,
                              int signal, double timeout_s) {
  TempDir tmp;
  // exec replaces the shell, so the pid is the CLI's own.
  const std::string cmd = "exec " + std::string(RIW_CLI_PATH) + " " + args + " >" + tmp.file("out") + " 2>" + tmp.file("err");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  CommandResult r;
  if (pid < 0) return r;
  const auto start = std::chrono::steady_clock::now();
  int status = 0;
  bool exited = false;
  while (!ready(readFile(tmp.file("err"))) &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < timeout_s) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;  // finished (or failed) before the trigger appeared
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!exited) {
    ::kill(pid, signal);
    ::waitpid(pid, &status, 0);
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  r.out = readFile(tmp.file("out"));
  r.err = readFile(tmp.file("err"));
  return r;
}

}  // namespace riw::test
