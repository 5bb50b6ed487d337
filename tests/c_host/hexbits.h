/* hexbits.h -- doubles as the 16 hex digits of their IEEE-754 bits, for the project's C
 * hosts that compare runs byte for byte (fmu_walk.c, fmu3_walk.c, libm_probe.c): no strtod
 * or printf of floats, whose hex support differs between C runtimes.  C99, header only.
 *
 *   read_bits(text, &x)     x from the first 16 characters of text (lower-case hex digits);
 *                           1, or 0 (x untouched) if one of them is not a digit
 *   bits_to_hex(x, text)    the 16 digits of x into text[0..15], text[16] = '\0'
 *   put_bits(x)             a space and the 16 digits of x to stdout (the walks' fields)
 */
#ifndef CONTACT_FMU_HEXBITS_H
#define CONTACT_FMU_HEXBITS_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

static inline int read_bits(const char *text, double *x)
{
    uint64_t u = 0;
    int i;
    for (i = 0; i < 16; i++) {
        const char c = text[i];
        const int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
        if (d < 0) return 0;
        u = u << 4 | (uint64_t)d;
    }
    memcpy(x, &u, sizeof *x);
    return 1;
}

static inline void bits_to_hex(double x, char text[17])
{
    static const char digits[] = "0123456789abcdef";
    uint64_t u;
    int i;
    memcpy(&u, &x, sizeof u);
    for (i = 15; i >= 0; i--, u >>= 4) text[i] = digits[u & 15];
    text[16] = '\0';
}

static inline void put_bits(double x)
{
    char text[17];
    bits_to_hex(x, text);
    fputc(' ', stdout);
    fputs(text, stdout);
}

#endif
