/* sfftrace's command: starts the renderer, sfftrace-render beside it, with glibc's malloc tuned
 * for few page faults.
 *
 * On virtual machines first-touch page faults are the largest cost of a simple render
 * (docs/performance.md, "Measurements behind the code"). glibc backs its large blocks with
 * transparent huge pages only when its tunable glibc.malloc.hugetlb is set as the process
 * starts, so where the kernel gives them on request ("[madvise]") this launcher sets it. It also
 * has the heap grow 32 MiB at a time (glibc.malloc.top_pad: with the default 128 KiB steps the
 * heap's huge pages stay 4 KiB pages at their first touch, and the reader's growing vectors
 * fault page by page). Only touched pages become resident. It is C and needs only libc, where a
 * renderer that restarts itself would load its libraries twice. A GLIBC_TUNABLES that already
 * names a tunable, with any value, keeps it. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char kRenderer[] = "sfftrace-render";

/* Whether the kernel gives transparent huge pages to memory that asks for them only. */
static int HugePagesOnRequest(void) {
    char modes[128] = "";
    FILE* f = fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    if (!f) return 0;
    const size_t n = fread(modes, 1, sizeof modes - 1, f);
    fclose(f);
    modes[n] = '\0';
    return strstr(modes, "[madvise]") != NULL;
}

/* Appends name=value to GLIBC_TUNABLES unless it names the tunable already. */
static void AddTunable(const char* name, const char* value) {
    const char* tunables = getenv("GLIBC_TUNABLES");
    if (tunables && strstr(tunables, name)) return;
    char joined[4096];
    const int n = tunables ? snprintf(joined, sizeof joined, "%s:%s=%s", tunables, name, value)
                           : snprintf(joined, sizeof joined, "%s=%s", name, value);
    if (n > 0 && (size_t)n < sizeof joined) setenv("GLIBC_TUNABLES", joined, 1);
}

int main(int argc, char** argv) {
    (void)argc;
    char path[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
    if (n < 0) {
        fprintf(stderr, "sfftrace: cannot find the directory of this program: %s\n",
                strerror(errno));
        return 127;
    }
    path[n] = '\0';
    char* slash = strrchr(path, '/');
    const size_t dir = slash ? (size_t)(slash - path + 1) : 0;
    if (dir + sizeof kRenderer > sizeof path) {
        fprintf(stderr, "sfftrace: the path of this program is too long\n");
        return 127;
    }
    memcpy(path + dir, kRenderer, sizeof kRenderer);
    if (HugePagesOnRequest()) AddTunable("glibc.malloc.hugetlb", "1");
    AddTunable("glibc.malloc.top_pad", "33554432");
    execv(path, argv);
    fprintf(stderr, "sfftrace: cannot start %s: %s\n", path, strerror(errno));
    return 127;
}
