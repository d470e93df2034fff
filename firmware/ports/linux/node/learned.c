/* learned.c - the tracker's learned state in a file (see learned.h). */
#include "learned.h"

#include "cli.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define PATH_CAP 4096u

static uint8_t g_buf[LEARNED_MAX_BYTES];
static char g_tmp[PATH_CAP + 32u];
static char g_dir[PATH_CAP];

/* Little-endian field of the file's header (diagnostics only: the core validates). */
static uint64_t le(const uint8_t *p, unsigned n)
{
    uint64_t v = 0u;
    for (unsigned i = 0u; i < n; ++i) v |= (uint64_t)p[i] << (8u * i);
    return v;
}

/* Names what differs between the saved header and t's configuration (NAVCTL_E_MISMATCH). */
static void explain_mismatch(const char *prog, const char *path, const mfac_t *t, size_t len)
{
    static const char *const names[8] = { "eta", "rho", "lambda", "mu", "alpha", "beta", "phi1", "eps" };
    const navctl_real_t mine[8] = { t->cfg.eta, t->cfg.rho, t->cfg.lambda, t->cfg.mu,
                                    t->cfg.alpha, t->cfg.beta, t->cfg.phi1, t->cfg.eps };
    const unsigned rs = g_buf[6];
    if (rs != sizeof(navctl_real_t)) {
        fprintf(stderr, "%s: --load-state %s: refused: saved with %u-byte reals, this build uses "
                "%u-byte reals\n", prog, path, rs, (unsigned)sizeof(navctl_real_t));
        return;
    }
    if (g_buf[7] != (uint8_t)t->cfg.law) {
        fprintf(stderr, "%s: --load-state %s: refused: saved with law %s, this run uses %s\n", prog,
                path, g_buf[7] ? "exponential" : "conventional",
                t->cfg.law == MFAC_LAW_CONVENTIONAL ? "conventional" : "exponential");
        return;
    }
    const uint64_t K = le(&g_buf[8], 4u);
    if (K != t->cfg.K) {
        fprintf(stderr, "%s: --load-state %s: refused: saved with K = %llu, this run uses K = %u\n",
                prog, path, (unsigned long long)K, (unsigned)t->cfg.K);
        return;
    }
    for (unsigned i = 0u; i < 8u && 16u + (i + 1u) * rs <= len; ++i) {
        navctl_real_t v;
        const uint64_t bits = le(&g_buf[16u + i * rs], rs);
        if (sizeof v == sizeof(uint64_t)) {
            const uint64_t b = bits;
            memcpy(&v, &b, sizeof v);
        } else {
            const uint32_t b = (uint32_t)bits;
            memcpy(&v, &b, sizeof b);
        }
        uint64_t mine_bits = 0u; /* the same bits the core compares (little-endian host) */
        memcpy(&mine_bits, &mine[i], sizeof mine[i]);
        if (bits != mine_bits) {
            fprintf(stderr, "%s: --load-state %s: refused: saved with %s = %.17g, this run uses "
                    "%s = %.17g (a learned state only continues the configuration it was made "
                    "with)\n", prog, path, names[i], (double)v, names[i], (double)mine[i]);
            return;
        }
    }
    fprintf(stderr, "%s: --load-state %s: refused: saved with another configuration\n", prog, path);
}

navctl_status_t learned_load_file(const char *prog, mfac_t *t, const char *path)
{
    size_t len = 0u;
    char why[160];
    /* a regular file of at most LEARNED_MAX_BYTES: a FIFO or a device is refused, never read */
    if (!cli_read_file_into(path, g_buf, sizeof g_buf, &len, why, sizeof why)) {
        if (strstr(why, "larger than") != NULL) {
            fprintf(stderr, "%s: --load-state %s: refused: not a valid learned state (%s)\n", prog,
                    path, why);
            return NAVCTL_E_CORRUPT;
        }
        const char *reason = strncmp(why, "cannot read file: ", 18) == 0 ? why + 18 : why;
        fprintf(stderr, "%s: --load-state %s: cannot open: %s\n", prog, path, reason);
        return NAVCTL_E_BUFFER;
    }
    const bool too_big = false;
    const navctl_status_t s = too_big ? NAVCTL_E_CORRUPT : mfac_load_state(t, g_buf, len);
    switch (s) {
    case NAVCTL_OK:
        break;
    case NAVCTL_E_CORRUPT:
        fprintf(stderr, "%s: --load-state %s: refused: not a valid learned state (%zu bytes; bad "
                "magic, version, length, checksum or values: the file is corrupted or "
                "truncated)\n", prog, path, len);
        break;
    case NAVCTL_E_MISMATCH:
        explain_mismatch(prog, path, t, len);
        break;
    default:
        fprintf(stderr, "%s: --load-state %s: refused: %s\n", prog, path, navctl_status_str(s));
        break;
    }
    return s;
}

/* Copies path's folder ("." if none) into g_dir; false if too long. */
static bool dir_of(const char *path)
{
    const size_t n = strlen(path);
    if (n == 0u || n >= PATH_CAP) return false;
    const char *slash = strrchr(path, '/');
    if (slash == NULL) {
        g_dir[0] = '.';
        g_dir[1] = '\0';
    } else if (slash == path) {
        g_dir[0] = '/';
        g_dir[1] = '\0';
    } else {
        memcpy(g_dir, path, (size_t)(slash - path));
        g_dir[slash - path] = '\0';
    }
    return true;
}

bool learned_path_writable(const char *prog, const char *path)
{
    if (!dir_of(path)) {
        fprintf(stderr, "%s: --save-state: invalid path %s\n", prog, path);
        return false;
    }
    struct stat sb;
    if (stat(g_dir, &sb) != 0 || !S_ISDIR(sb.st_mode) || access(g_dir, W_OK | X_OK) != 0) {
        fprintf(stderr, "%s: --save-state %s: the folder %s is missing or not writable\n", prog,
                path, g_dir);
        return false;
    }
    char why[160];
    if (!cli_output_ok(path, why, sizeof why)) { /* a directory, /proc/x.bin, ... */
        fprintf(stderr, "%s: --save-state %s: %s\n", prog, path, why);
        return false;
    }
    return true;
}

static bool write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0u) {
        const ssize_t r = write(fd, p, n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        p += r;
        n -= (size_t)r;
    }
    return true;
}

navctl_status_t learned_save_file(const char *prog, const mfac_t *t, const char *path)
{
    size_t len = 0u;
    const navctl_status_t s = mfac_save_state(t, g_buf, sizeof g_buf, &len);
    if (s != NAVCTL_OK) {
        fprintf(stderr, "%s: --save-state %s: not saved: %s%s\n", prog, path, navctl_status_str(s),
                s == NAVCTL_E_STATE ? " (the tracker is not at an iteration boundary after a "
                "completed iteration)" : "");
        return s;
    }
    if (!dir_of(path)) {
        fprintf(stderr, "%s: --save-state: invalid path %s\n", prog, path);
        return NAVCTL_E_BUFFER;
    }
    const int tn = snprintf(g_tmp, sizeof g_tmp, "%s.tmp.%ld", path, (long)getpid());
    if (tn < 0 || (size_t)tn >= sizeof g_tmp) {
        fprintf(stderr, "%s: --save-state: path too long %s\n", prog, path);
        return NAVCTL_E_BUFFER;
    }
    const int fd = open(g_tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) {
        fprintf(stderr, "%s: --save-state %s: cannot create %s: %s\n", prog, path, g_tmp, strerror(errno));
        return NAVCTL_E_BUFFER;
    }
    bool ok = write_all(fd, g_buf, len) && fsync(fd) == 0;
    const int err = errno;
    if (close(fd) != 0) ok = false;
    if (ok && rename(g_tmp, path) != 0) ok = false;
    if (!ok) {
        fprintf(stderr, "%s: --save-state %s: writing failed: %s\n", prog, path, strerror(err ? err : errno));
        (void)unlink(g_tmp);
        return NAVCTL_E_BUFFER;
    }
    const int dfd = open(g_dir, O_RDONLY);
    if (dfd >= 0) { /* make the rename durable; best effort */
        (void)fsync(dfd);
        (void)close(dfd);
    }
    return NAVCTL_OK;
}
