/*
 * lcm_url.h - the LCM URL rules of every navctl LCM program (the node, the C plant): resolve a
 * URL exactly as liblcm's lcm_create does, check its form, and apply the network rule (LCM
 * multicast only inside a private network namespace) to the URL that liblcm will really use.
 * The SIL harness (its LCM bus module) applies the same rules in Python. Header only (static functions):
 * the node and the plant share no object file.
 *
 * Resolution (liblcm 1.5, lcm.c): an empty URL means $LCM_DEFAULT_URL when that is set and not
 * empty, else LCM's default "udpm://239.255.76.67:7667?ttl=0". Form: "PROVIDER://NETWORK[?opts]"
 * with PROVIDER one of liblcm's: udpm, mpudpm, tcpq (network), memq, file (local).
 */
#ifndef NAVCTL_LCM_URL_H
#define NAVCTL_LCM_URL_H

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NAVCTL_LCM_LIB_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0" /* liblcm's LCM_DEFAULT_URL */

/* The URL lcm_create(url) uses: url itself unless NULL or empty, else $LCM_DEFAULT_URL unless
 * unset or empty, else liblcm's default. */
static inline const char *navctl_lcm_url_resolve(const char *url)
{
    if (url != NULL && url[0] != '\0') return url;
    const char *env = getenv("LCM_DEFAULT_URL");
    if (env != NULL && env[0] != '\0') return env;
    return NAVCTL_LCM_LIB_DEFAULT_URL;
}

/* Copies the provider of a resolved url into buf (n bytes); false if url is not of the form
 * PROVIDER://... with one of liblcm's providers. */
static inline bool navctl_lcm_url_provider(const char *url, char *buf, size_t n)
{
    static const char *const known[] = { "udpm", "mpudpm", "tcpq", "memq", "file" };
    const char *sep = url != NULL ? strstr(url, "://") : NULL;
    if (sep == NULL || sep == url || (size_t)(sep - url) >= n) return false;
    memcpy(buf, url, (size_t)(sep - url));
    buf[sep - url] = '\0';
    for (size_t i = 0; i < sizeof known / sizeof known[0]; ++i) {
        if (strcmp(buf, known[i]) == 0) return true;
    }
    return false;
}

/* True if the provider sends over the network (multicast or TCP): the network rule applies. */
static inline bool navctl_lcm_provider_networked(const char *provider)
{
    return strcmp(provider, "memq") != 0 && strcmp(provider, "file") != 0;
}

/* The network rule for the resolved url: a networked provider only when lo is the only
 * interface of this network namespace (or NAVCTL_ALLOW_NETWORK=1). False with the reason on
 * stderr (prog: the program's name). */
static inline bool navctl_lcm_url_network_ok(const char *prog, const char *url)
{
    char provider[16];
    if (!navctl_lcm_url_provider(url, provider, sizeof provider)) {
        fprintf(stderr, "%s: invalid LCM URL '%s'\n", prog, url);
        return false;
    }
    if (!navctl_lcm_provider_networked(provider)) return true;
    const char *allow = getenv("NAVCTL_ALLOW_NETWORK");
    if (allow != NULL && strcmp(allow, "1") == 0) return true;
    FILE *f = fopen("/proc/self/net/dev", "r");
    if (f == NULL) {
        fprintf(stderr, "%s: cannot read /proc/self/net/dev to check the network namespace\n", prog);
        return false;
    }
    char line[512];
    bool ok = true;
    int n = 0;
    while (ok && fgets(line, sizeof line, f) != NULL) {
        char *colon = strchr(line, ':');
        if (++n <= 2 || colon == NULL) continue; /* two header lines */
        *colon = '\0';
        const char *name = line + strspn(line, " ");
        if (strcmp(name, "lo") != 0) {
            fprintf(stderr, "%s: refusing LCM %s (%s): this network namespace has interface %s "
                    "besides lo, and LCM traffic must not leave the machine. Run through "
                    "`python -m sil ...` (a private namespace), or set NAVCTL_ALLOW_NETWORK=1 on "
                    "a network meant for it.\n", prog, provider, url, name);
            ok = false;
        }
    }
    fclose(f);
    return ok;
}

#endif
