/* bm_io.c - line-buffered console output over semihosting (see bm_io.h). */
#include "bm_io.h"

#include <string.h>

#include "semihost.h"

static char g_line[128];
static unsigned g_n;

void bm_flush(void)
{
    if (g_n == 0u) return;
    g_line[g_n] = '\0';
    bm_sh_write0(g_line);
    g_n = 0u;
}

static void putc_(char c)
{
    g_line[g_n++] = c;
    if (c == '\n' || g_n >= sizeof g_line - 1u) bm_flush();
}

void bm_puts(const char *s)
{
    while (*s != '\0') putc_(*s++);
}

void bm_putu(uint64_t v)
{
    char b[21];
    unsigned i = 0u;
    do {
        b[i++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    while (i > 0u) putc_(b[--i]);
}

void bm_puti(int64_t v)
{
    if (v < 0) {
        putc_('-');
        bm_putu((uint64_t)0 - (uint64_t)v);
    } else {
        bm_putu((uint64_t)v);
    }
}

void bm_puthex(uint64_t v, unsigned digits)
{
    static const char hx[] = "0123456789abcdef";
    putc_('0');
    putc_('x');
    for (unsigned i = digits; i > 0u; --i) putc_(hx[(v >> (4u * (i - 1u))) & 0xFu]);
}

void bm_putbits(double d)
{
    uint64_t b;
    memcpy(&b, &d, sizeof b);
    bm_puthex(b, 16u);
}

void bm_putd(double d)
{
    if (d != d) { bm_puts("nan"); return; }
    if (d < 0.0) { putc_('-'); d = -d; }
    if (d > 1.7e308) { bm_puts("inf"); return; }
    if (d == 0.0) { bm_puts("0"); return; }
    int e = 0;
    while (d >= 10.0) { d /= 10.0; ++e; }
    while (d < 1.0) { d *= 10.0; --e; }
    uint64_t m = (uint64_t)(d * 1e8 + 0.5);
    if (m >= 1000000000u) { m /= 10u; ++e; }
    putc_((char)('0' + (int)(m / 100000000u)));
    putc_('.');
    char b[8];
    for (int i = 7; i >= 0; --i) { b[i] = (char)('0' + (int)(m % 10u)); m /= 10u; }
    for (int i = 0; i < 8; ++i) putc_(b[i]);
    putc_('e');
    bm_puti(e);
}
