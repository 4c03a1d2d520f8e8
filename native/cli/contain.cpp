#include "contain.h"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

namespace nurbs_atlas::cli {

namespace {

int stageFd = -1;  // the child's end of the stage pipe

std::string signalText(int sig) {
    const char* name = sigabbrev_np(sig);
    const char* what = strsignal(sig);
    return std::string("SIG") + (name ? name : std::to_string(sig).c_str()) + (what ? std::string(", ") + what : "");
}

}  // namespace

void containedStage(const std::string& stage) {
    if (stageFd < 0) return;
    const std::string line = stage + "\n";
    // One write per stage: the parent reads whole lines (a pipe write of under PIPE_BUF is atomic).
    [[maybe_unused]] const ssize_t n = write(stageFd, line.data(), line.size());
}

int runContained(const std::string& file, const ContainLimits& limits, const std::function<int()>& job) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error(std::string("cannot start a reader process: pipe: ") + std::strerror(errno));
    std::fflush(nullptr);
    std::cout.flush();
    std::cerr.flush();
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
        close(fds[0]);
        close(fds[1]);
        throw std::runtime_error(std::string("cannot start a reader process: fork: ") + std::strerror(errno));
    }
    if (pid == 0) {
        // Killed with its parent (the add-on kills the parent when Esc is pressed or the time
        // limit passes): no reader outlives the process waiting for it.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(1);
        close(fds[0]);
        stageFd = fds[1];
        if (limits.memoryBytes > 0.0) {
            const rlimit r{static_cast<rlim_t>(limits.memoryBytes), static_cast<rlim_t>(limits.memoryBytes)};
            setrlimit(RLIMIT_AS, &r);
        }
        int code = 1;
        try {
            code = job();
        } catch (const std::bad_alloc&) {
            std::cerr << "nurbs-atlas: " << file << ": ran out of memory\n";
            code = 1;
        } catch (const std::exception& e) {
            std::cerr << "nurbs-atlas: " << e.what() << "\n";
            code = 1;
        }
        std::cout.flush();
        std::cerr.flush();
        std::fflush(nullptr);
        _exit(code);  // no static destructors or atexit handlers of the parent's state
    }
    close(fds[1]);
    fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
    std::string stage = "starting", pending;
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    bool timedOut = false;
    rusage usage{};
    for (;;) {
        pollfd p{fds[0], POLLIN, 0};
        poll(&p, 1, 50);
        char buf[4096];
        ssize_t n;
        while ((n = read(fds[0], buf, sizeof buf)) > 0) {
            pending.append(buf, static_cast<std::size_t>(n));
            for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos; pending.erase(0, nl + 1))
                stage = pending.substr(0, nl);
        }
        const pid_t w = wait4(pid, &status, WNOHANG, &usage);
        if (w == pid) break;
        if (w < 0 && errno != EINTR) {
            close(fds[0]);
            throw std::runtime_error(std::string("waiting for the reader process: ") + std::strerror(errno));
        }
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (limits.seconds > 0.0 && elapsed > limits.seconds) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            timedOut = true;
            break;
        }
    }
    close(fds[0]);
    if (timedOut) {
        std::cerr << "nurbs-atlas: " << file << ": timed out after " << limits.seconds << " s while " << stage
                  << " (the limit is --timeout SECONDS)\n";
        return 1;
    }
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        std::cerr << "nurbs-atlas: " << file << ": crashed (" << signalText(sig) << ") while " << stage;
        // Near the limit an allocation that fails inside Open CASCADE can end as a fault.
        const double peak = static_cast<double>(usage.ru_maxrss) * 1024.0;
        if (limits.memoryBytes > 0.0 && peak > 0.5 * limits.memoryBytes)
            std::cerr << " (or ran out of memory: the limit is " << static_cast<long long>(limits.memoryBytes / (1 << 20))
                      << " MB, --memory-limit MB)";
        if (stage.find("Open CASCADE") != std::string::npos) std::cerr << "; the file is probably damaged";
        std::cerr << "\n";
        return 1;
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace nurbs_atlas::cli
