/* replay.c - runs a fuzz target's LLVMFuzzerTestOneInput on every file named on the command
 * line (or in the folders named), without libFuzzer: make test replays the seed corpus. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path)
{
    char *buf = NULL;
    size_t n = 0;
    char err[160];
    /* the one capped reader of the host programs (cli.h): a regular file of at most 16 MiB */
    if (!cli_read_file(path, CLI_FILE_MAX_BYTES, &buf, &n, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", path, err);
        return 1;
    }
    LLVMFuzzerTestOneInput((const uint8_t *)buf, n);
    free(buf);
    return 0;
}

int main(int argc, char **argv)
{
    int files = 0, fails = 0;
    for (int i = 1; i < argc; ++i) {
        struct stat st;
        if (stat(argv[i], &st) != 0) { perror(argv[i]); return 2; }
        if (!S_ISDIR(st.st_mode)) { fails += run_file(argv[i]); files++; continue; }
        DIR *d = opendir(argv[i]);
        if (d == NULL) { perror(argv[i]); return 2; }
        struct dirent *e;
        while ((e = readdir(d)) != NULL) {
            if (e->d_name[0] == '.') continue;
            char path[4096];
            snprintf(path, sizeof path, "%s/%s", argv[i], e->d_name);
            fails += run_file(path);
            files++;
        }
        closedir(d);
    }
    printf("replayed %d inputs, %d unreadable\n", files, fails);
    return fails ? 1 : (files ? 0 : 2);
}
