/*
 * alloc_count.c - LD_PRELOAD interposer for the allocation test (tests/sil/test_alloc.py):
 * counts malloc, calloc, realloc, free (and the aligned allocators) of a whole process and,
 * at exit, writes "malloc N calloc N realloc N free N aligned N" to the file named by
 * $NAVCTL_ALLOC_OUT (nothing when unset). The real work is done by glibc's __libc_*
 * functions, so no dlsym bootstrapping is needed. Counters are atomic (LCM has threads).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);
extern void *__libc_memalign(size_t align, size_t n);

static unsigned long g_malloc, g_calloc, g_realloc, g_free, g_aligned;

static void count(unsigned long *c)
{
    __atomic_add_fetch(c, 1ul, __ATOMIC_RELAXED);
}

/* Counted malloc: glibc's. */
void *malloc(size_t n)
{
    count(&g_malloc);
    return __libc_malloc(n);
}

/* Counted calloc: glibc's. */
void *calloc(size_t n, size_t size)
{
    count(&g_calloc);
    return __libc_calloc(n, size);
}

/* Counted realloc: glibc's. */
void *realloc(void *p, size_t n)
{
    count(&g_realloc);
    return __libc_realloc(p, n);
}

/* Counted free (free(NULL) too: it is a call all the same). */
void free(void *p)
{
    count(&g_free);
    __libc_free(p);
}

/* Counted posix_memalign: glibc's memalign after the POSIX argument checks. */
int posix_memalign(void **out, size_t align, size_t n)
{
    count(&g_aligned);
    if (align < sizeof(void *) || (align & (align - 1u)) != 0u) return EINVAL;
    void *p = __libc_memalign(align, n);
    if (p == NULL) return ENOMEM;
    *out = p;
    return 0;
}

/* Counted aligned_alloc. */
void *aligned_alloc(size_t align, size_t n)
{
    count(&g_aligned);
    return __libc_memalign(align, n);
}

/* Counted memalign. */
void *memalign(size_t align, size_t n)
{
    count(&g_aligned);
    return __libc_memalign(align, n);
}

/* Writes the counts at process exit (no allocation: a stack buffer and write(2)). */
__attribute__((destructor)) static void report(void)
{
    const char *path = getenv("NAVCTL_ALLOC_OUT");
    if (path == NULL || path[0] == '\0') return;
    char line[256];
    const int n = snprintf(line, sizeof line, "malloc %lu calloc %lu realloc %lu free %lu aligned %lu\n",
                           __atomic_load_n(&g_malloc, __ATOMIC_RELAXED),
                           __atomic_load_n(&g_calloc, __ATOMIC_RELAXED),
                           __atomic_load_n(&g_realloc, __ATOMIC_RELAXED),
                           __atomic_load_n(&g_free, __ATOMIC_RELAXED),
                           __atomic_load_n(&g_aligned, __ATOMIC_RELAXED));
    const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || n <= 0) return;
    (void)write(fd, line, (size_t)n);
    (void)close(fd);
}
