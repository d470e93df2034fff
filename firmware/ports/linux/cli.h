/* cli.h - strict command-line value parsing shared by the host programs (Linux port). */
#ifndef NAVCTL_CLI_H
#define NAVCTL_CLI_H

#include <stdbool.h>
#include <stdint.h>

/* Parses the whole of s as a finite double into *out; false (and *out untouched) otherwise. */
bool cli_parse_double(const char *s, double *out);

/* Parses the whole of s as a decimal integer in [lo, hi] into *out; false otherwise. */
bool cli_parse_long(const char *s, long lo, long hi, long *out);

/* For "--name=value" or "--name value" forms: if argv[*i] is option `name`, stores its value
 * in *val (advancing *i past a separate value) and returns 1; returns 0 if argv[*i] is not
 * that option; returns -1 if it is but the value is missing. */
int cli_opt(int argc, char **argv, int *i, const char *name, const char **val);

/* Prints "PROG VERSION" to stdout (the --version output of every program). */
void cli_print_version(const char *prog);

#endif
