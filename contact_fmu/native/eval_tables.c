/* eval_tables.c -- a test and debugging tool, not part of the core: reads one beta per line
 * from stdin (anything strtod reads: decimal, C99 hex, inf, nan) and prints, per line, the
 * status of cf_hertz_values and its eight outputs in C99 hex (%a, exact):
 *
 *     status P_H dP_H delta_H ddelta_H phi dphi Lambda dLambda
 *
 * Used by tests/test_native_tables.py to run the evaluator under ASan + UBSan.  Exits 2 on
 * a line it cannot parse. */
#include "tables.h"

#include <stdio.h>
#include <stdlib.h>

int main(void)
{
    char line[256];
    while (fgets(line, sizeof line, stdin) != NULL) {
        char *end;
        double beta = strtod(line, &end);
        cf_HertzValues v = {0, 0, 0, 0, 0, 0, 0, 0};
        int status;
        if (end == line) {
            fprintf(stderr, "eval_tables: cannot read a number from: %s", line);
            return 2;
        }
        status = cf_hertz_values(beta, &v);
        printf("%d %a %a %a %a %a %a %a %a\n", status, v.P_H, v.dP_H, v.delta_H, v.ddelta_H,
               v.phi, v.dphi, v.Lambda, v.dLambda);
    }
    return 0;
}
