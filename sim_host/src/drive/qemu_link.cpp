// The firmware under QEMU as a ByteLink (hmcl-sim --target qemu): starting
// qemu-system-arm on the mps2-an500 image with -icount, its link by
// semihosting FIFOs or UART 0 on its stdin/stdout, reading and writing
// it, and QEMU's end (its exit status and stderr in the errors).
#include "hmcl/sim/drive/target_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "link_io.hpp"

namespace hmcl::sim {
namespace {

using std::chrono::milliseconds;
using namespace link_io;

// `name` as execvp would find it; empty if it is not there.
std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : std::string{};
  const char* path = std::getenv("PATH");
  std::string folders = path ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= folders.size()) {
    const std::size_t end = std::min(folders.find(':', start), folders.size());
    const std::string candidate = (end > start ? folders.substr(start, end - start) : std::string(".")) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return {};
}

// The semihosting link's two FIFOs (boards/qemu-mps2-an500, board.hpp), in a
// private folder that goes as soon as both ends are open (or with the link).
class LinkFifos {
 public:
  LinkFifos() {
    char folder_template[] = "/tmp/hmcl-link-XXXXXX";
    if (::mkdtemp(folder_template) == nullptr) {
      throw LinkError("cannot create a folder for the link's FIFOs: " + errno_text());
    }
    folder_ = folder_template;
    from_target_ = folder_ + "/from-target";
    to_target_ = folder_ + "/to-target";
    for (const std::string& fifo : {from_target_, to_target_}) {
      if (::mkfifo(fifo.c_str(), 0600) != 0) {
        const std::string reason = errno_text();
        remove();
        throw LinkError("cannot create the link FIFO " + fifo + ": " + reason);
      }
    }
  }
  ~LinkFifos() { remove(); }
  const std::string& from_target() const { return from_target_; }
  const std::string& to_target() const { return to_target_; }
  void remove() {
    if (folder_.empty()) return;
    ::unlink(from_target_.c_str());
    ::unlink(to_target_.c_str());
    ::rmdir(folder_.c_str());
    folder_.clear();
  }

 private:
  std::string folder_, from_target_, to_target_;
};

class QemuProcessLink final : public ByteLink {
 public:
  explicit QemuProcessLink(const QemuOptions& options) : options_(options) {
    program_path_ = find_program(options.program);
    if (program_path_.empty()) {
      throw LinkError("QEMU not found: '" + options.program +
                      "' is not on PATH (install qemu-system-arm, e.g. apt-get install qemu-system-arm, or set "
                      "HMCL_QEMU to the program)");
    }
    if (const auto problem = qemu_image_problem(options.image)) throw LinkError(*problem);
    ::signal(SIGPIPE, SIG_IGN);  // a dead QEMU must be an error message, not a silent exit
    char stderr_template[] = "/tmp/hmcl-qemu-stderr-XXXXXX";
    stderr_fd_ = ::mkostemp(stderr_template, O_CLOEXEC);
    if (stderr_fd_ >= 0) ::unlink(stderr_template);  // kept open, read back when QEMU fails

    const std::string icount = "shift=" + std::to_string(options.icount_shift) + ",sleep=on";
    std::vector<std::string> arguments{program_path_, "-M", "mps2-an500", "-nographic", "-monitor", "none"};
    // The child's stdin and stdout: the UART's pipes, or nothing (the
    // semihosting link's QEMU has no use for them; what it prints goes with its stderr).
    int child_stdin = -1, child_stdout = -1;
    if (options.link == QemuLink::uart) {
      int to_qemu[2], from_qemu[2];
      if (::pipe2(to_qemu, O_CLOEXEC) != 0 || ::pipe2(from_qemu, O_CLOEXEC) != 0) {
        throw LinkError("cannot create pipes to QEMU: " + errno_text());
      }
      child_stdin = to_qemu[0];
      child_stdout = from_qemu[1];
      to_qemu_ = to_qemu[1];
      from_qemu_ = from_qemu[0];
      arguments.insert(arguments.end(), {"-chardev", "stdio,id=link,signal=off", "-serial", "chardev:link",
                                         "-semihosting-config", "enable=on,target=native"});
    } else {
      fifos_.emplace();
      // Open now, before QEMU: the firmware's open of it for writing never waits.
      from_qemu_ = ::open(fifos_->from_target().c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
      if (from_qemu_ < 0) throw LinkError("cannot open the link FIFO " + fifos_->from_target() + ": " + errno_text());
      child_stdin = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
      child_stdout = stderr_fd_;
      arguments.insert(arguments.end(), {"-serial", "null", "-semihosting-config",
                                         "enable=on,target=native,arg=semihosting-link,arg=" + fifos_->from_target() +
                                             ",arg=" + fifos_->to_target()});
    }
    arguments.insert(arguments.end(), {"-icount", icount, "-kernel", options.image});
    pid_ = ::fork();
    if (pid_ < 0) throw LinkError("cannot start QEMU: " + errno_text());
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive hmcl-sim
      if (child_stdin >= 0) ::dup2(child_stdin, STDIN_FILENO);
      if (child_stdout >= 0) ::dup2(child_stdout, STDOUT_FILENO);
      if (stderr_fd_ >= 0) ::dup2(stderr_fd_, STDERR_FILENO);
      std::vector<char*> argv;
      for (auto& a : arguments) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(program_path_.c_str(), argv.data());
      std::_Exit(127);
    }
    if (child_stdin >= 0) ::close(child_stdin);
    if (options.link == QemuLink::uart) {
      ::close(child_stdout);
      set_nonblocking(to_qemu_);
      connected_ = true;
    }
    set_nonblocking(from_qemu_);
  }

  ~QemuProcessLink() override {
    if (to_qemu_ >= 0) ::close(to_qemu_);
    if (from_qemu_ >= 0) ::close(from_qemu_);
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGTERM);
      if (!reap(milliseconds(2000))) {
        ::kill(pid_, SIGKILL);
        (void)reap(milliseconds(2000));
      }
    }
    if (stderr_fd_ >= 0) ::close(stderr_fd_);
  }

  void write(std::span<const std::uint8_t> bytes) override {
    if (!connected(milliseconds(10'000))) {
      throw LinkError("QEMU did not open the link's FIFO " + fifos_->to_target() + " within 10000 ms" + exit_report());
    }
    try {
      write_all(to_qemu_, bytes, milliseconds(10'000), "QEMU");
    } catch (const LinkError& e) {
      throw LinkError(std::string(e.what()) + exit_report());
    }
  }

  std::size_t read(std::span<std::uint8_t> buffer, milliseconds timeout) override {
    if (!connected(timeout)) return 0;
    // Waiting first: a reply is never there yet when the drive asks for it
    // (a read would only fail with EAGAIN, one system call more per period).
    if (wait_for(from_qemu_, POLLIN, timeout) == 0) return 0;
    for (;;) {
      const ssize_t n = ::read(from_qemu_, buffer.data(), buffer.size());
      if (n > 0) return static_cast<std::size_t>(n);
      if (n == 0) throw LinkError("the target closed the link" + exit_report());
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) throw LinkError("reading from QEMU failed: " + errno_text());
      if (wait_for(from_qemu_, POLLIN, timeout) == 0) return 0;
    }
  }

  std::string describe() const override {
    return "QEMU (" + program_path_ + " -M mps2-an500 -icount shift=" + std::to_string(options_.icount_shift) +
           ", image " + options_.image +
           (options_.link == QemuLink::uart ? ", link UART 0" : ", link semihosting FIFOs") + ")";
  }

 private:
  // Whether the semihosting link's FIFOs are open both ways, waiting at
  // most `within` for the firmware to open them (the UART's pipes always
  // are). The firmware opens the FIFO it writes first, which we hold open
  // for reading, so once it also has the other open for reading our
  // non-blocking open of it for writing succeeds: until then it fails with
  // ENXIO. Throws when QEMU exits first.
  // (A reader thread and a writer thread may both be the first to ask.)
  bool connected(milliseconds within) {
    if (connected_.load(std::memory_order_acquire)) return true;
    const std::lock_guard lock(connect_mutex_);
    if (to_qemu_ >= 0) return true;
    const auto deadline = std::chrono::steady_clock::now() + within;
    for (;;) {
      to_qemu_ = ::open(fifos_->to_target().c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
      if (to_qemu_ >= 0) {
        fifos_->remove();
        connected_.store(true, std::memory_order_release);
        return true;
      }
      if (errno != ENXIO && errno != EINTR) {
        throw LinkError("cannot open the link FIFO " + fifos_->to_target() + ": " + errno_text());
      }
      if (reap(milliseconds(0))) throw LinkError("the target closed the link" + exit_report());
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(milliseconds(1));
    }
  }

  bool reap(milliseconds within) {
    const auto deadline = std::chrono::steady_clock::now() + within;
    while (true) {
      int status = 0;
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        reaped_ = true;
        exit_status_ = status;
        return true;
      }
      if (done < 0 || std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(milliseconds(5));
    }
  }

  // ": QEMU exited with status 1 (...)" plus the end of its stderr.
  std::string exit_report() {
    std::string report;
    if (!reaped_) (void)reap(milliseconds(2000));
    if (reaped_) {
      if (WIFEXITED(exit_status_)) {
        const int code = WEXITSTATUS(exit_status_);
        report = ": QEMU exited with status " + std::to_string(code);
        if (code == 1) report += " (the firmware stopped through semihosting: it faulted, or QEMU failed to start)";
        if (code == 127) report += " (it could not be started)";
      } else if (WIFSIGNALED(exit_status_)) {
        report = ": QEMU was killed by signal " + std::to_string(WTERMSIG(exit_status_));
      }
    } else {
      report = ": QEMU is still running";
    }
    if (stderr_fd_ >= 0) {
      std::string text(4096, '\0');
      const off_t size = ::lseek(stderr_fd_, 0, SEEK_END);
      const off_t from = size > static_cast<off_t>(text.size()) ? size - static_cast<off_t>(text.size()) : 0;
      const ssize_t n = ::pread(stderr_fd_, text.data(), text.size(), from);
      text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
      while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
      if (!text.empty()) report += "; QEMU said: " + text;
    }
    return report;
  }

  QemuOptions options_;
  std::optional<LinkFifos> fifos_;  // the semihosting link's
  std::mutex connect_mutex_;
  std::atomic<bool> connected_{false};  // to_qemu_ is open (the UART's pipe at once)
  std::string program_path_;
  pid_t pid_ = -1;
  int to_qemu_ = -1;
  int from_qemu_ = -1;
  int stderr_fd_ = -1;
  bool reaped_ = false;
  int exit_status_ = 0;
};

}  // namespace

QemuLink parse_qemu_link(const std::string& text) {
  if (text == "semihosting") return QemuLink::semihosting;
  if (text == "uart") return QemuLink::uart;
  throw std::invalid_argument("--qemu-link must be semihosting or uart, got '" + text + "'");
}

std::optional<std::string> qemu_image_problem(const std::string& image) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(image, ec)) {
    return "firmware image '" + image +
           "' not found: build it with 'cmake --preset qemu && cmake --build --preset qemu', or name another with "
           "--image PATH (or HMCL_QEMU_IMAGE)";
  }
  if (::access(image.c_str(), R_OK) != 0) return "firmware image '" + image + "' cannot be read: " + errno_text();
  return std::nullopt;
}

std::unique_ptr<ByteLink> start_qemu(const QemuOptions& options) { return std::make_unique<QemuProcessLink>(options); }

}  // namespace hmcl::sim
