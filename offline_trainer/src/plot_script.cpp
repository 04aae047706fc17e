#include "plot_script.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "data_files.hpp"
#include "output_file.hpp"

extern char** environ;

namespace hgp {

bool run_plot_script(const std::string& python, const std::string& script_name, const std::string& data_path,
                     const std::string& png_path, std::string* error) {
  // The script writes the temporary (its name ends in png_path's, so matplotlib still sees
  // the format); it replaces png_path only when the script succeeded.
  OutputFile png;
  if (!png.open(png_path, error)) return false;
  const std::string script = data_file("scripts/" + script_name);
  std::vector<std::string> args = {python, script, data_path, png.temporary_path()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(&a[0]);
  argv.push_back(nullptr);
  // The script's stderr (one line on failure) is captured and folded into *error, so that a
  // failed plot is one line from hgp-train.
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) {
    *error = std::string("plot: pipe: ") + std::strerror(errno);
    return false;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  std::string child_stderr;
  char buffer[512];
  ssize_t got = 0;
  while ((got = read(pipe_fds[0], buffer, sizeof buffer)) > 0) child_stderr.append(buffer, size_t(got));
  close(pipe_fds[0]);
  if (spawned != 0) {
    *error = "plot: cannot run " + python + " (" + std::strerror(spawned) + ")";
    return false;
  }
  int status = 0;
  const bool waited = waitpid(pid, &status, 0) == pid;
  if (!waited || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    while (!child_stderr.empty() && (child_stderr.back() == '\n' || child_stderr.back() == '\r'))
      child_stderr.pop_back();
    const size_t last_line = child_stderr.find_last_of('\n');
    const std::string reason =
        last_line == std::string::npos ? child_stderr : child_stderr.substr(last_line + 1);
    *error = "plot failed: " + (reason.empty() ? script + " exited abnormally" : reason);
    return false;
  }
  return png.commit(error);
}

}  // namespace hgp
