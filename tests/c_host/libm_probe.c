/* libm_probe.c -- the C math library functions the native core calls, on given arguments,
 * as the bits of their results: to find which function of another platform's libm gives
 * other doubles than glibc's (tests/test_native_platforms.py).  C99.
 *
 * stdin, one call a line:  NAME X Y   (NAME log exp cos acos pow sqrt; X, Y the 16 hex digits
 *                                      of the arguments' IEEE-754 bits; Y only used by pow)
 * stdout, one line each:   the 16 hex digits of the result's bits
 * Compiled with -fno-builtin, so that each call reaches the library.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "hexbits.h" /* read_bits, bits_to_hex */

int main(void)
{
    char name[16], a[32], b[32];
    while (scanf("%15s %31s %31s", name, a, b) == 3) {
        double x, y, r;
        char text[17];
        if (!read_bits(a, &x) || !read_bits(b, &y)) return 2;
        if (strcmp(name, "log") == 0) r = log(x);
        else if (strcmp(name, "exp") == 0) r = exp(x);
        else if (strcmp(name, "cos") == 0) r = cos(x);
        else if (strcmp(name, "acos") == 0) r = acos(x);
        else if (strcmp(name, "pow") == 0) r = pow(x, y);
        else if (strcmp(name, "sqrt") == 0) r = sqrt(x);
        else return 2;
        bits_to_hex(r, text);
        puts(text);
    }
    return 0;
}
