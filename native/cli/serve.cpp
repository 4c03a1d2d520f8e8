#include "serve.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace nurbs_atlas::cli {

namespace {

std::vector<std::string> splitTabs(const std::string& line) {
    std::vector<std::string> out(1);
    for (char c : line) {
        if (c == '\t') out.emplace_back();
        else out.back() += c;
    }
    return out;
}

bool writeAll(int fd, const std::string& s) {
    std::size_t at = 0;
    while (at < s.size()) {
        const ssize_t n = write(fd, s.data() + at, s.size() - at);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        at += static_cast<std::size_t>(n);
    }
    return true;
}

/// Runs `run(arguments)` in this process with stdout discarded and stderr into a file, which
/// it returns as text: for a job that forks for its risky part itself (one fork instead of two).
std::string runHere(const std::vector<std::string>& arguments, const std::function<int(const std::vector<std::string>&)>& run,
                    int& code) {
    char name[] = "/tmp/nurbs_atlas_serve_XXXXXX";
    const int file = mkstemp(name);
    if (file < 0) {
        code = 1;
        return std::string("nurbs-atlas serve: mkstemp: ") + std::strerror(errno) + "\n";
    }
    unlink(name);
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    const int out = dup(STDOUT_FILENO), err = dup(STDERR_FILENO), null = open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    dup2(file, STDERR_FILENO);
    close(null);
    code = run(arguments);
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    close(out);
    close(err);
    std::string text;
    char buf[65536];
    lseek(file, 0, SEEK_SET);
    for (ssize_t n; (n = read(file, buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
    close(file);
    return text;
}

/// Runs one request (in a fork unless it contains itself) and answers it.
void answer(const std::vector<std::string>& arguments, const std::function<int(const std::vector<std::string>&)>& run,
            bool containsItself) {
    int err[2];
    std::string text;
    int code = 1, sig = 0;
    if (containsItself) {
        text = runHere(arguments, run, code);
    } else if (pipe(err) != 0) {
        text = std::string("nurbs-atlas serve: pipe: ") + std::strerror(errno) + "\n";
    } else {
        std::fflush(nullptr);
        std::cerr.flush();
        const pid_t server = getpid();
        const pid_t pid = fork();
        if (pid == 0) {
            prctl(PR_SET_PDEATHSIG, SIGKILL);  // no request outlives the server
            if (getppid() != server) _exit(1);
            close(err[0]);
            dup2(err[1], STDERR_FILENO);
            close(err[1]);
            const int null = open("/dev/null", O_WRONLY);
            if (null >= 0) dup2(null, STDOUT_FILENO);
            const int r = run(arguments);
            std::cout.flush();
            std::cerr.flush();
            std::fflush(nullptr);
            _exit(r);
        }
        close(err[1]);
        if (pid < 0) {
            text = std::string("nurbs-atlas serve: fork: ") + std::strerror(errno) + "\n";
        } else {
            char buf[65536];
            for (;;) {
                const ssize_t n = read(err[0], buf, sizeof buf);
                if (n < 0 && errno == EINTR) continue;
                if (n <= 0) break;
                text.append(buf, static_cast<std::size_t>(n));
            }
            int status = 0;
            while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
            }
            if (WIFEXITED(status)) code = WEXITSTATUS(status);
            if (WIFSIGNALED(status)) sig = WTERMSIG(status);
        }
        close(err[0]);
    }
    const std::string header = std::to_string(code) + " " + std::to_string(sig) + " " + std::to_string(text.size()) + "\n";
    if (!writeAll(STDOUT_FILENO, header + text)) _exit(0);  // the host is gone
}

}  // namespace

int serve(const std::function<int(const std::vector<std::string>&)>& run,
          const std::function<bool(const std::vector<std::string>&)>& containsItself) {
    std::string line;
    while (std::getline(std::cin, line)) {
        if (line.empty()) continue;
        const std::vector<std::string> arguments = splitTabs(line);
        answer(arguments, run, containsItself(arguments));
    }
    return 0;
}

}  // namespace nurbs_atlas::cli
