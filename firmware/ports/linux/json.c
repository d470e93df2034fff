/* json.c - strict JSON parser (see json.h). Recursive descent with a depth limit. */
#include "json.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *s;
    size_t len;
    size_t pos;
    char *err;
    size_t errlen;
    bool failed;
} parser_t;

static void fail(parser_t *p, const char *fmt, ...)
{
    if (p->failed) return;
    p->failed = true;
    size_t line = 1, col = 1;
    for (size_t i = 0; i < p->pos && i < p->len; i++) {
        if (p->s[i] == '\n') {
            line++;
            col = 1;
        } else {
            col++;
        }
    }
    if (p->err == NULL || p->errlen == 0) return;
    char msg[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(p->err, p->errlen, "line %zu column %zu: %s", line, col, msg);
}

static void skip_ws(parser_t *p)
{
    while (p->pos < p->len) {
        char c = p->s[p->pos];
        if (c == ' ' || c == '\t' || c == '\n' || c == '\r') p->pos++;
        else break;
    }
}

static bool match(parser_t *p, const char *lit)
{
    size_t n = strlen(lit);
    if (p->len - p->pos >= n && memcmp(p->s + p->pos, lit, n) == 0) {
        p->pos += n;
        return true;
    }
    return false;
}

static json_value_t *new_value(parser_t *p, json_type_t t)
{
    json_value_t *v = calloc(1, sizeof *v);
    if (v == NULL) {
        fail(p, "out of memory");
        return NULL;
    }
    v->type = t;
    return v;
}

/* ---------------------------------------------------------------- strings */
typedef struct {
    char *buf;
    size_t len, cap;
} sbuf_t;

static bool sb_put(sbuf_t *b, char c)
{
    if (b->len + 1 >= b->cap) {
        size_t nc = b->cap ? b->cap * 2 : 32;
        char *nb = realloc(b->buf, nc);
        if (nb == NULL) return false;
        b->buf = nb;
        b->cap = nc;
    }
    b->buf[b->len++] = c;
    b->buf[b->len] = '\0';
    return true;
}

static bool sb_utf8(sbuf_t *b, uint32_t cp)
{
    if (cp < 0x80) return sb_put(b, (char)cp);
    if (cp < 0x800) {
        return sb_put(b, (char)(0xC0 | (cp >> 6))) && sb_put(b, (char)(0x80 | (cp & 0x3F)));
    }
    if (cp < 0x10000) {
        return sb_put(b, (char)(0xE0 | (cp >> 12))) && sb_put(b, (char)(0x80 | ((cp >> 6) & 0x3F))) &&
               sb_put(b, (char)(0x80 | (cp & 0x3F)));
    }
    return sb_put(b, (char)(0xF0 | (cp >> 18))) && sb_put(b, (char)(0x80 | ((cp >> 12) & 0x3F))) &&
           sb_put(b, (char)(0x80 | ((cp >> 6) & 0x3F))) && sb_put(b, (char)(0x80 | (cp & 0x3F)));
}

static int hex4(parser_t *p, uint32_t *out)
{
    if (p->len - p->pos < 4) return 0;
    uint32_t v = 0;
    for (int i = 0; i < 4; i++) {
        char c = p->s[p->pos + (size_t)i];
        v <<= 4;
        if (c >= '0' && c <= '9') v |= (uint32_t)(c - '0');
        else if (c >= 'a' && c <= 'f') v |= (uint32_t)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F') v |= (uint32_t)(c - 'A' + 10);
        else return 0;
    }
    p->pos += 4;
    *out = v;
    return 1;
}

/* Length of the well-formed UTF-8 sequence at s[0..avail) (RFC 3629: no overlong forms, no
 * surrogates, at most U+10FFFF), or 0 if it is not one. */
static size_t utf8_len(const unsigned char *s, size_t avail)
{
    const unsigned char c = s[0];
    size_t n;
    uint32_t cp, min;
    if (c < 0x80) return 1;
    if (c >= 0xC2 && c <= 0xDF) { n = 2; cp = c & 0x1Fu; min = 0x80; }
    else if (c >= 0xE0 && c <= 0xEF) { n = 3; cp = c & 0x0Fu; min = 0x800; }
    else if (c >= 0xF0 && c <= 0xF4) { n = 4; cp = c & 0x07u; min = 0x10000; }
    else return 0;
    if (avail < n) return 0;
    for (size_t i = 1; i < n; i++) {
        if ((s[i] & 0xC0u) != 0x80u) return 0;
        cp = (cp << 6) | (s[i] & 0x3Fu);
    }
    if (cp < min || cp > 0x10FFFFu || (cp >= 0xD800u && cp <= 0xDFFFu)) return 0;
    return n;
}

/* Parses a string starting at the opening quote; returns a malloc'd buffer (len in *n).
 * Its bytes must be well-formed UTF-8 (RFC 8259 section 8.1). */
static char *parse_string_raw(parser_t *p, size_t *n)
{
    sbuf_t b = {NULL, 0, 0};
    if (!sb_put(&b, '\0')) goto oom;
    b.len = 0;
    p->pos++; /* opening quote */
    for (;;) {
        if (p->pos >= p->len) {
            fail(p, "unterminated string");
            goto bad;
        }
        unsigned char c = (unsigned char)p->s[p->pos];
        if (c == '"') {
            p->pos++;
            break;
        }
        if (c < 0x20) {
            fail(p, "control character in string");
            goto bad;
        }
        if (c >= 0x80) {
            const size_t k = utf8_len((const unsigned char *)p->s + p->pos, p->len - p->pos);
            if (k == 0) {
                fail(p, "invalid UTF-8 in string (byte 0x%02x)", c);
                goto bad;
            }
            for (size_t i = 0; i < k; i++) {
                if (!sb_put(&b, p->s[p->pos + i])) goto oom;
            }
            p->pos += k;
            continue;
        }
        if (c != '\\') {
            if (!sb_put(&b, (char)c)) goto oom;
            p->pos++;
            continue;
        }
        p->pos++;
        if (p->pos >= p->len) {
            fail(p, "unterminated string");
            goto bad;
        }
        char e = p->s[p->pos++];
        char out = 0;
        switch (e) {
        case '"': out = '"'; break;
        case '\\': out = '\\'; break;
        case '/': out = '/'; break;
        case 'b': out = '\b'; break;
        case 'f': out = '\f'; break;
        case 'n': out = '\n'; break;
        case 'r': out = '\r'; break;
        case 't': out = '\t'; break;
        case 'u': {
            uint32_t cp;
            if (!hex4(p, &cp)) {
                fail(p, "bad \\u escape");
                goto bad;
            }
            if (cp >= 0xD800 && cp <= 0xDBFF) {
                uint32_t lo;
                if (!(match(p, "\\u") && hex4(p, &lo) && lo >= 0xDC00 && lo <= 0xDFFF)) {
                    fail(p, "unpaired surrogate in \\u escape");
                    goto bad;
                }
                cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
            } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
                fail(p, "unpaired surrogate in \\u escape");
                goto bad;
            }
            if (!sb_utf8(&b, cp)) goto oom;
            continue;
        }
        default:
            p->pos--;
            fail(p, "bad escape '\\%c'", e);
            goto bad;
        }
        if (!sb_put(&b, out)) goto oom;
    }
    *n = b.len;
    return b.buf;
oom:
    fail(p, "out of memory");
bad:
    free(b.buf);
    return NULL;
}

/* ---------------------------------------------------------------- numbers */
static bool is_digit(char c)
{
    return c >= '0' && c <= '9';
}

static json_value_t *parse_number(parser_t *p)
{
    size_t st = p->pos;
    if (match(p, "NaN")) {
        json_value_t *v = new_value(p, JSON_NUMBER);
        if (v) v->number = NAN;
        return v;
    }
    if (match(p, "Infinity") || match(p, "-Infinity")) {
        json_value_t *v = new_value(p, JSON_NUMBER);
        if (v) v->number = (p->s[st] == '-') ? -INFINITY : INFINITY;
        return v;
    }
    size_t i = p->pos;
    const char *s = p->s;
    if (i < p->len && s[i] == '-') i++;
    if (i >= p->len || !is_digit(s[i])) {
        fail(p, "invalid number");
        return NULL;
    }
    if (s[i] == '0') {
        i++;
    } else {
        while (i < p->len && is_digit(s[i])) i++;
    }
    if (i < p->len && s[i] == '.') {
        i++;
        if (i >= p->len || !is_digit(s[i])) {
            p->pos = i;
            fail(p, "invalid number: digit expected after '.'");
            return NULL;
        }
        while (i < p->len && is_digit(s[i])) i++;
    }
    if (i < p->len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < p->len && (s[i] == '+' || s[i] == '-')) i++;
        if (i >= p->len || !is_digit(s[i])) {
            p->pos = i;
            fail(p, "invalid number: digit expected in exponent");
            return NULL;
        }
        while (i < p->len && is_digit(s[i])) i++;
    }
    size_t n = i - st;
    char *tok = malloc(n + 1);
    if (tok == NULL) {
        fail(p, "out of memory");
        return NULL;
    }
    memcpy(tok, s + st, n);
    tok[n] = '\0';
    json_value_t *v = new_value(p, JSON_NUMBER);
    if (v) v->number = strtod(tok, NULL); /* overflow: +-HUGE_VAL = +-inf */
    free(tok);
    p->pos = i;
    return v;
}

/* ---------------------------------------------------------------- values */
static json_value_t *parse_value(parser_t *p, int depth);

static bool push_item(json_value_t *v, json_value_t *item, char *key, size_t *cap)
{
    if (v->n == *cap) {
        size_t nc = *cap ? *cap * 2 : 4;
        json_value_t **ni = realloc(v->items, nc * sizeof(json_value_t *));
        if (ni == NULL) return false;
        v->items = ni;
        if (v->type == JSON_OBJECT) {
            char **nk = realloc(v->keys, nc * sizeof *nk);
            if (nk == NULL) return false;
            v->keys = nk;
        }
        *cap = nc;
    }
    v->items[v->n] = item;
    if (v->type == JSON_OBJECT) v->keys[v->n] = key;
    v->n++;
    return true;
}

static json_value_t *parse_array(parser_t *p, int depth)
{
    json_value_t *v = new_value(p, JSON_ARRAY);
    if (v == NULL) return NULL;
    size_t cap = 0;
    p->pos++; /* [ */
    skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == ']') {
        p->pos++;
        return v;
    }
    for (;;) {
        skip_ws(p);
        json_value_t *item = parse_value(p, depth + 1);
        if (item == NULL) goto bad;
        if (!push_item(v, item, NULL, &cap)) {
            json_free(item);
            fail(p, "out of memory");
            goto bad;
        }
        skip_ws(p);
        if (p->pos < p->len && p->s[p->pos] == ',') {
            p->pos++;
            continue;
        }
        if (p->pos < p->len && p->s[p->pos] == ']') {
            p->pos++;
            return v;
        }
        fail(p, "',' or ']' expected");
        goto bad;
    }
bad:
    json_free(v);
    return NULL;
}

static json_value_t *parse_object(parser_t *p, int depth)
{
    json_value_t *v = new_value(p, JSON_OBJECT);
    if (v == NULL) return NULL;
    size_t cap = 0;
    p->pos++; /* { */
    skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == '}') {
        p->pos++;
        return v;
    }
    for (;;) {
        skip_ws(p);
        if (p->pos >= p->len || p->s[p->pos] != '"') {
            fail(p, "object key (a string) expected");
            goto bad;
        }
        size_t kpos = p->pos;
        size_t klen = 0;
        char *key = parse_string_raw(p, &klen);
        if (key == NULL) goto bad;
        if (strlen(key) != klen) {
            p->pos = kpos;
            fail(p, "NUL character in object key");
            free(key);
            goto bad;
        }
        for (size_t k = 0; k < v->n; k++) {
            if (strcmp(v->keys[k], key) == 0) {
                p->pos = kpos;
                fail(p, "duplicate key \"%s\"", key);
                free(key);
                goto bad;
            }
        }
        skip_ws(p);
        if (p->pos >= p->len || p->s[p->pos] != ':') {
            fail(p, "':' expected");
            free(key);
            goto bad;
        }
        p->pos++;
        skip_ws(p);
        json_value_t *item = parse_value(p, depth + 1);
        if (item == NULL) {
            free(key);
            goto bad;
        }
        if (!push_item(v, item, key, &cap)) {
            json_free(item);
            free(key);
            fail(p, "out of memory");
            goto bad;
        }
        skip_ws(p);
        if (p->pos < p->len && p->s[p->pos] == ',') {
            p->pos++;
            continue;
        }
        if (p->pos < p->len && p->s[p->pos] == '}') {
            p->pos++;
            return v;
        }
        fail(p, "',' or '}' expected");
        goto bad;
    }
bad:
    json_free(v);
    return NULL;
}

static json_value_t *parse_value(parser_t *p, int depth)
{
    if (depth > JSON_MAX_DEPTH) {
        fail(p, "nesting deeper than %d", JSON_MAX_DEPTH);
        return NULL;
    }
    skip_ws(p);
    if (p->pos >= p->len) {
        fail(p, "unexpected end of input");
        return NULL;
    }
    char c = p->s[p->pos];
    if (c == '{') return parse_object(p, depth);
    if (c == '[') return parse_array(p, depth);
    if (c == '"') {
        size_t n = 0;
        char *s = parse_string_raw(p, &n);
        if (s == NULL) return NULL;
        json_value_t *v = new_value(p, JSON_STRING);
        if (v == NULL) {
            free(s);
            return NULL;
        }
        v->string = s;
        v->len = n;
        return v;
    }
    if (match(p, "true") || match(p, "false")) {
        json_value_t *v = new_value(p, JSON_BOOL);
        if (v) v->boolean = (c == 't');
        return v;
    }
    if (match(p, "null")) return new_value(p, JSON_NULL);
    if (c == '-' || is_digit(c) || c == 'N' || c == 'I') return parse_number(p);
    if (c >= 0x20 && c < 0x7f) fail(p, "unexpected character '%c'", c);
    else fail(p, "unexpected byte 0x%02x", (unsigned)(unsigned char)c);
    return NULL;
}

json_value_t *json_parse(const char *text, size_t len, char *err, size_t errlen)
{
    if (err != NULL && errlen > 0) err[0] = '\0';
    parser_t p = {text, len, 0, err, errlen, false};
    if (text == NULL) {
        fail(&p, "no input");
        return NULL;
    }
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) {
        fail(&p, "UTF-8 byte-order mark at the start (not allowed in JSON: save the file "
                 "without it)");
        return NULL;
    }
    json_value_t *v = parse_value(&p, 0);
    if (v == NULL) return NULL;
    skip_ws(&p);
    if (p.pos != p.len) {
        fail(&p, "extra data after the value");
        json_free(v);
        return NULL;
    }
    return v;
}

void json_free(json_value_t *v)
{
    if (v == NULL) return;
    for (size_t i = 0; i < v->n; i++) {
        json_free(v->items[i]);
        if (v->keys != NULL) free(v->keys[i]);
    }
    free(v->items);
    free(v->keys);
    free(v->string);
    free(v);
}

const json_value_t *json_get(const json_value_t *obj, const char *key)
{
    if (obj == NULL || obj->type != JSON_OBJECT || key == NULL) return NULL;
    for (size_t i = 0; i < obj->n; i++) {
        if (strcmp(obj->keys[i], key) == 0) return obj->items[i];
    }
    return NULL;
}

const char *json_type_name(json_type_t t)
{
    switch (t) {
    case JSON_NULL: return "null";
    case JSON_BOOL: return "boolean";
    case JSON_NUMBER: return "number";
    case JSON_STRING: return "string";
    case JSON_ARRAY: return "array";
    case JSON_OBJECT: return "object";
    default: return "?";
    }
}
