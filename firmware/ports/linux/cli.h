/* cli.h - strict command-line value parsing shared by the host programs (Linux port). */
#ifndef NAVCTL_CLI_H
#define NAVCTL_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Parses the whole of s as a finite double into *out; false (and *out untouched) otherwise.
 * The value is strtod's correctly rounded double, as Python's float() reads it: an underflow
 * (a subnormal such as 1e-320, or 0 for 1e-400) is accepted, an overflow (1e999) is not. The
 * JSON loader (json.c) reads numbers by the same rule. */
bool cli_parse_double(const char *s, double *out);

/* Parses the whole of s as a decimal integer in [lo, hi] into *out; false otherwise. */
bool cli_parse_long(const char *s, long lo, long hi, long *out);

/* For "--name=value" or "--name value" forms: if argv[*i] is option `name`, stores its value
 * in *val (advancing *i past a separate value) and returns 1; returns 0 if argv[*i] is not
 * that option; returns -1 if it is but the value is missing. */
int cli_opt(int argc, char **argv, int *i, const char *name, const char **val);

/* Prints "PROG VERSION" to stdout (the --version output of every program). */
void cli_print_version(const char *prog);

/* ------------------------------------------------------------------ files (hostile input)
 * Every file a host program reads goes through cli_read_file*: a regular file of at most cap
 * bytes (CLI_FILE_MAX_BYTES for the text files), opened without blocking: a FIFO, a device
 * (/dev/zero), a directory or a larger file is refused with a reason, never read without end.
 * Every output path is checked with cli_output_ok before a run starts. Reasons are written to
 * err without the path (the caller names the file and the option). */
#define CLI_FILE_MAX_BYTES ((size_t)16u << 20) /* 16 MiB */

/* Reads the regular file at path (at most cap bytes) into a new buffer with a NUL after its
 * *len bytes (*buf: free with free()). False with "cannot read file: REASON" in err. */
bool cli_read_file(const char *path, size_t cap, char **buf, size_t *len, char *err, size_t errlen);

/* As cli_read_file into the caller's buffer buf of cap bytes (no allocation, no NUL added). */
bool cli_read_file_into(const char *path, void *buf, size_t cap, size_t *len, char *err,
                        size_t errlen);

/* True if path can be written as an output file: not empty, not a directory, its folder exists
 * and a file can be created there (a new file is created and removed again; an existing one is
 * opened without truncation and without blocking, so a FIFO without reader is refused).
 * False with the reason in err. */
bool cli_output_ok(const char *path, char *err, size_t errlen);

/* True if the output paths a and b name the same file (the same device and inode; for a file
 * not there yet, the same folder and name). */
bool cli_same_file(const char *a, const char *b);

#endif
