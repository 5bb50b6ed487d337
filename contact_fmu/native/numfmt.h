/* numfmt.h -- decimal text of a double as Python writes it, for the core's messages.
 *
 * The law's refusals (law/parameters.py, law/machine.py) quote numbers with repr(x) and
 * format(x, ".6g"); the native core fills a message buffer with the same text, so it has to
 * write the same digits.  Both are computed from the exact decimal value of the double (a
 * base-1e9 big integer on the stack), not from the C library's printf: no allocation, no
 * I/O, no locale, and the same text on every platform.  C99, no globals.
 */
#ifndef CONTACT_FMU_NATIVE_NUMFMT_H
#define CONTACT_FMU_NATIVE_NUMFMT_H

#include <stddef.h>

/* the longest text either function writes, with its terminating NUL (repr: 17 digits, a
 * sign, "0." and up to 3 zeros, or an exponent; %.Ng with N <= 17 the same) */
#define CF_NUM_TEXT 32

/* repr(x): the shortest decimal that reads back as x (the nearest such when there are
 * several), in fixed notation for 1e-4 <= |x| < 1e16 (with ".0" when it is whole), else
 * d.ddde+XX; "inf", "-inf", "nan", "0.0", "-0.0".  Writes at most n bytes including the NUL
 * (truncating if n < CF_NUM_TEXT); returns the length of the full text. */
size_t cf_fmt_repr(double x, char *out, size_t n);

/* format(x, ".Pg") for 1 <= prec <= 17: x correctly rounded (ties to even) to prec
 * significant digits, trailing zeros removed, fixed notation when the decimal exponent X
 * satisfies -4 <= X < prec, else d.ddde+XX.  Same buffer rule as cf_fmt_repr. */
size_t cf_fmt_g(double x, int prec, char *out, size_t n);

#endif
