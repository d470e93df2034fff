/* cli.c - strict command-line value parsing shared by the host programs. */
#include "cli.h"

#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef NAVCTL_VERSION_STR
#define NAVCTL_VERSION_STR "unknown"
#endif

bool cli_parse_double(const char *s, double *out)
{
    if (s == NULL || *s == '\0') return false;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v)) return false;
    /* ERANGE: overflow gives +-HUGE_VAL (refused above, not finite); underflow gives the
     * correctly rounded subnormal or 0, accepted as the JSON loader and Python accept it */
    if (errno == ERANGE && fabs(v) > DBL_MIN) return false;
    *out = v;
    return true;
}

bool cli_parse_long(const char *s, long lo, long hi, long *out)
{
    if (s == NULL || *s == '\0') return false;
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || v < lo || v > hi) return false;
    *out = v;
    return true;
}

int cli_opt(int argc, char **argv, int *i, const char *name, const char **val)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0) return 0;
    if (a[n] == '=') { *val = a + n + 1; return 1; }
    if (a[n] != '\0') return 0;
    if (*i + 1 >= argc) return -1;
    *i += 1;
    *val = argv[*i];
    return 1;
}

void cli_print_version(const char *prog)
{
    printf("%s %s\n", prog, NAVCTL_VERSION_STR);
}

/* ---------------------------------------------------------------- files */
static bool ferr(char *err, size_t errlen, const char *what, const char *why)
{
    if (err != NULL && errlen > 0) snprintf(err, errlen, "%s: %s", what, why);
    return false;
}

/* Opens path for reading without blocking and checks it is a regular file of at most cap
 * bytes; the descriptor, or -1 with the reason in err. */
static int open_regular(const char *path, size_t cap, size_t *size, char *err, size_t errlen)
{
    if (path == NULL || path[0] == '\0') {
        ferr(err, errlen, "cannot read file", "empty file name");
        return -1;
    }
    const int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        ferr(err, errlen, "cannot read file", strerror(errno));
        return -1;
    }
    struct stat st;
    const char *why = NULL;
    char big[96];
    if (fstat(fd, &st) != 0) why = strerror(errno);
    else if (S_ISDIR(st.st_mode)) why = "is a directory";
    else if (S_ISFIFO(st.st_mode)) why = "is a FIFO (pipe), not a regular file";
    else if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) why = "is a device, not a regular file";
    else if (!S_ISREG(st.st_mode)) why = "not a regular file";
    else if ((unsigned long long)st.st_size > (unsigned long long)cap) {
        snprintf(big, sizeof big, "larger than the limit of %zu bytes (%lld bytes)", cap,
                 (long long)st.st_size);
        why = big;
    }
    if (why != NULL) {
        ferr(err, errlen, "cannot read file", why);
        (void)close(fd);
        return -1;
    }
    *size = (size_t)st.st_size;
    return fd;
}

/* Reads fd to its end into buf (cap bytes); false if it holds more (it grew) or on error. */
static bool read_all(int fd, unsigned char *buf, size_t cap, size_t *len, bool *too_big)
{
    size_t n = 0;
    *too_big = false;
    for (;;) {
        if (n == cap) {
            unsigned char extra;
            ssize_t r;
            do r = read(fd, &extra, 1); while (r < 0 && errno == EINTR);
            *too_big = r > 0;
            *len = n;
            return r == 0;
        }
        const ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) return false;
        if (r == 0) break;
        n += (size_t)r;
    }
    *len = n;
    return true;
}

static bool read_done(int fd, bool ok, bool too_big, size_t cap, char *err, size_t errlen)
{
    const int e = errno;
    (void)close(fd);
    if (ok) return true;
    if (too_big) {
        char why[64];
        snprintf(why, sizeof why, "larger than the limit of %zu bytes", cap);
        return ferr(err, errlen, "cannot read file", why);
    }
    return ferr(err, errlen, "cannot read file", strerror(e));
}

bool cli_read_file_into(const char *path, void *buf, size_t cap, size_t *len, char *err,
                        size_t errlen)
{
    size_t size = 0;
    const int fd = open_regular(path, cap, &size, err, errlen);
    if (fd < 0) return false;
    bool too_big = false;
    const bool ok = read_all(fd, buf, cap, len, &too_big);
    return read_done(fd, ok, too_big, cap, err, errlen);
}

bool cli_read_file(const char *path, size_t cap, char **buf, size_t *len, char *err, size_t errlen)
{
    *buf = NULL;
    *len = 0;
    size_t size = 0;
    const int fd = open_regular(path, cap, &size, err, errlen);
    if (fd < 0) return false;
    unsigned char *b = malloc(size + 1u);
    if (b == NULL) {
        (void)close(fd);
        return ferr(err, errlen, "cannot read file", "out of memory");
    }
    bool too_big = false;
    size_t n = 0;
    const bool ok = read_all(fd, b, size, &n, &too_big);
    if (too_big) { /* it grew after fstat */
        (void)close(fd);
        free(b);
        return ferr(err, errlen, "cannot read file", "it changed while being read");
    }
    if (!read_done(fd, ok, false, cap, err, errlen)) {
        free(b);
        return false;
    }
    b[n] = '\0';
    *buf = (char *)b;
    *len = n;
    return true;
}

/* The folder of path ("." if none) into dir (n bytes); the name part in *name. */
static bool split_path(const char *path, char *dir, size_t n, const char **name)
{
    const char *slash = strrchr(path, '/');
    if (slash == NULL) {
        if (n < 2) return false;
        dir[0] = '.';
        dir[1] = '\0';
        *name = path;
        return true;
    }
    const size_t dl = slash == path ? 1u : (size_t)(slash - path);
    if (dl >= n) return false;
    memcpy(dir, path, dl);
    dir[dl] = '\0';
    *name = slash + 1;
    return true;
}

bool cli_output_ok(const char *path, char *err, size_t errlen)
{
    if (path == NULL || path[0] == '\0') return ferr(err, errlen, "cannot write", "empty file name");
    struct stat st;
    if (stat(path, &st) == 0) {
        if (S_ISDIR(st.st_mode)) return ferr(err, errlen, "cannot write", "is a directory");
        const int fd = open(path, O_WRONLY | O_NONBLOCK | O_CLOEXEC); /* no O_TRUNC: a probe */
        if (fd < 0) {
            return ferr(err, errlen, "cannot write",
                        errno == ENXIO ? "a FIFO with no reader" : strerror(errno));
        }
        (void)close(fd);
        return true;
    }
    if (errno != ENOENT) return ferr(err, errlen, "cannot write", strerror(errno));
    char dir[4096];
    const char *name = NULL;
    if (!split_path(path, dir, sizeof dir, &name)) return ferr(err, errlen, "cannot write", "path too long");
    if (name[0] == '\0') return ferr(err, errlen, "cannot write", "names a folder, not a file");
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        return ferr(err, errlen, "cannot write", "its folder does not exist");
    }
    const int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) return ferr(err, errlen, "cannot create", strerror(errno));
    (void)close(fd);
    (void)unlink(path); /* the probe leaves nothing behind */
    return true;
}

/* Identity of an output path: its inode, or its folder's inode and its name. */
static bool out_id(const char *path, dev_t *dev, ino_t *ino, const char **name)
{
    struct stat st;
    if (stat(path, &st) == 0) {
        *dev = st.st_dev;
        *ino = st.st_ino;
        *name = NULL;
        return true;
    }
    char dir[4096];
    if (!split_path(path, dir, sizeof dir, name) || stat(dir, &st) != 0) return false;
    *dev = st.st_dev;
    *ino = st.st_ino;
    return true;
}

bool cli_same_file(const char *a, const char *b)
{
    if (a == NULL || b == NULL) return false;
    if (strcmp(a, b) == 0) return true;
    dev_t da, db;
    ino_t ia, ib;
    const char *na = NULL, *nb = NULL;
    if (!out_id(a, &da, &ia, &na) || !out_id(b, &db, &ib, &nb)) return false;
    if (da != db || ia != ib) return false;
    if (na == NULL && nb == NULL) return true;
    return na != NULL && nb != NULL && strcmp(na, nb) == 0;
}
