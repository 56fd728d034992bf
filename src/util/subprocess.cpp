#include "util/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>

extern char** environ;

namespace sfft {

namespace {

// Closes the descriptors it holds when it goes out of scope.
struct Fds {
    int fd[6] = {-1, -1, -1, -1, -1, -1};  // in (read, write), out (read, write), err (r, w)
    ~Fds() {
        for (int f : fd)
            if (f >= 0) close(f);
    }
    void Close(int i) {
        if (fd[i] >= 0) close(fd[i]);
        fd[i] = -1;
    }
};

std::string ErrnoText(int e) {
    return std::strerror(e);
}

}  // namespace

std::string ProcessResult::HowItEnded() const {
    if (!started) return "could not be run: " + startError;
    if (signal != 0) return "killed by signal " + std::to_string(signal);
    return "exit status " + std::to_string(exitStatus);
}

ProcessResult RunProgram(const std::vector<std::string>& argv, const std::string* input) {
    ProcessResult result;
    if (argv.empty() || argv[0].empty()) {
        result.startError = "no program named";
        return result;
    }
    Fds p;
    bool ok = pipe2(p.fd + 2, O_CLOEXEC) == 0 && pipe2(p.fd + 4, O_CLOEXEC) == 0;
    if (ok && input) ok = pipe2(p.fd, O_CLOEXEC) == 0;
    if (ok && !input) ok = (p.fd[0] = open("/dev/null", O_RDONLY | O_CLOEXEC)) >= 0;
    if (!ok) {
        result.startError = ErrnoText(errno);
        return result;
    }

    // A child that ends before reading all its input must not kill us with SIGPIPE: block it
    // in this thread while writing, and give the child the signal state it would have had.
    sigset_t pipeOnly, oldMask;
    sigemptyset(&pipeOnly);
    sigaddset(&pipeOnly, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipeOnly, &oldMask);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, p.fd[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&actions, p.fd[3], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, p.fd[5], STDERR_FILENO);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setsigmask(&attr, &oldMask);
    posix_spawnattr_setsigdefault(&attr, &pipeOnly);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    const int spawnError = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (spawnError != 0) {
        pthread_sigmask(SIG_SETMASK, &oldMask, nullptr);
        result.startError = ErrnoText(spawnError);
        return result;
    }
    result.started = true;
    p.Close(0);
    p.Close(3);
    p.Close(5);

    size_t written = 0;
    if (input && input->empty()) p.Close(1);
    if (p.fd[1] >= 0) fcntl(p.fd[1], F_SETFL, fcntl(p.fd[1], F_GETFL) | O_NONBLOCK);
    char buf[65536];
    while (p.fd[1] >= 0 || p.fd[2] >= 0 || p.fd[4] >= 0) {
        pollfd fds[3];
        int n = 0;
        int which[3];
        const int watched[3] = {1, 2, 4};
        for (int i : watched) {
            if (p.fd[i] < 0) continue;
            fds[n] = {p.fd[i], static_cast<short>(i == 1 ? POLLOUT : POLLIN), 0};
            which[n++] = i;
        }
        if (poll(fds, n, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int k = 0; k < n; ++k) {
            if (fds[k].revents == 0) continue;
            const int i = which[k];
            if (i == 1) {
                const ssize_t w = write(p.fd[1], input->data() + written, input->size() - written);
                if (w > 0) written += static_cast<size_t>(w);
                if ((w < 0 && errno != EAGAIN && errno != EINTR) || written == input->size())
                    p.Close(1);  // done, or the program stopped reading (EPIPE)
            } else {
                const ssize_t r = read(p.fd[i], buf, sizeof buf);
                if (r > 0)
                    (i == 2 ? result.out : result.err).append(buf, static_cast<size_t>(r));
                else if (r == 0 || (errno != EAGAIN && errno != EINTR))
                    p.Close(i);
            }
        }
    }
    // Drop a SIGPIPE raised by the writes above before unblocking it.
    const timespec zero{0, 0};
    while (sigtimedwait(&pipeOnly, nullptr, &zero) == SIGPIPE) {
    }
    pthread_sigmask(SIG_SETMASK, &oldMask, nullptr);

    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            result.startError = ErrnoText(errno);
            return result;
        }
    }
    if (WIFEXITED(status)) result.exitStatus = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
    return result;
}

bool ProgramExists(const std::string& program) {
    auto executable = [](const std::string& path) {
        struct stat st {};
        return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
               access(path.c_str(), X_OK) == 0;
    };
    if (program.empty()) return false;
    if (program.find('/') != std::string::npos) return executable(program);
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "/usr/bin:/bin";
    size_t start = 0;
    while (start <= dirs.size()) {
        size_t end = dirs.find(':', start);
        if (end == std::string::npos) end = dirs.size();
        const std::string dir = dirs.substr(start, end - start);
        if (executable((dir.empty() ? std::string(".") : dir) + "/" + program)) return true;
        start = end + 1;
    }
    return false;
}

}  // namespace sfft
