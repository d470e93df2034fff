/*
 * json.h - a small strict JSON (RFC 8259) parser for the host programs (Linux port).
 * Builds a tree on the heap at set-up; nothing here runs in the control loop.
 * Strict: one value per text, no trailing commas, no comments, no duplicate object keys,
 * no control characters in strings, valid \u escapes (surrogate pairs checked), strings of
 * well-formed UTF-8 only, no byte-order mark, nesting at most JSON_MAX_DEPTH. One extension,
 * the same as Python's json module: the tokens NaN,
 * Infinity and -Infinity are numbers (so that a validator can name the field that holds them).
 * Numbers are converted with strtod (correctly rounded, as Python's float()); overflow gives
 * +-inf, which the validator rejects as non-finite; underflow gives the subnormal or 0, which
 * is accepted (the same rule as cli_parse_double for options).
 */
#ifndef NAVCTL_JSON_H
#define NAVCTL_JSON_H

#include <stdbool.h>
#include <stddef.h>

#define JSON_MAX_DEPTH 64

typedef enum { JSON_NULL, JSON_BOOL, JSON_NUMBER, JSON_STRING, JSON_ARRAY, JSON_OBJECT } json_type_t;

typedef struct json_value json_value_t;
struct json_value {
    json_type_t type;
    bool boolean;          /* JSON_BOOL */
    double number;         /* JSON_NUMBER */
    char *string;          /* JSON_STRING: UTF-8, NUL-terminated (len bytes, may hold NUL) */
    size_t len;            /* JSON_STRING length in bytes */
    size_t n;              /* JSON_ARRAY / JSON_OBJECT: number of items */
    json_value_t **items;  /* items (object values in file order) */
    char **keys;           /* JSON_OBJECT: keys, parallel to items */
};

/* Parses text[0..len) into a new tree (free with json_free). On error returns NULL and
 * writes "line L column C: reason" to err (errlen bytes, may be 0). */
json_value_t *json_parse(const char *text, size_t len, char *err, size_t errlen);

/* Frees a tree from json_parse (NULL is ignored). */
void json_free(json_value_t *v);

/* The value of key in object obj, or NULL (also when obj is not an object). */
const json_value_t *json_get(const json_value_t *obj, const char *key);

/* The JSON type's name ("null", "boolean", "number", "string", "array", "object"). */
const char *json_type_name(json_type_t t);

#endif
