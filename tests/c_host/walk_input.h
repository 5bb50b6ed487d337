/* walk_input.h -- the input side of the walk hosts fmu_walk.c (FMI 2.0) and fmu3_walk.c
 * (FMI 3.0), which read the same command lines (see fmu_walk.c): the order of their value
 * references, the VRS argument, and the parameter line.  C99, header only; hexbits.h reads
 * the reals.
 *
 *   R_R ... R_F, N_VRS                 indices into VRS (R,mu,...,z, then the 8 outputs)
 *   parse_vrs(text, vr)                the N_VRS comma-separated numbers of text; 1, or 0
 *   parse_parameters(line, p)          "P R mu nu sigma W k_support jkr control"; 1, or 0
 *   input_index(control)               the index (R_DELTA, R_FAPP, R_Z) of the mode's input
 */
#ifndef CONTACT_FMU_WALK_INPUT_H
#define CONTACT_FMU_WALK_INPUT_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hexbits.h"

enum { R_R, R_MU, R_NU, R_SIGMA, R_W, R_K, R_JKR, R_CONTROL, R_DELTA, R_FAPP, R_Z, R_F,
       N_VRS = R_F + 8 };

typedef struct {
    double p[6]; /* R mu nu sigma W k_support */
    int jkr;     /* 0 or 1 */
    char control[32];
} Parameters;

static inline int parse_vrs(const char *text, unsigned long vr[N_VRS])
{
    const char *s = text;
    int i;
    for (i = 0; i < N_VRS; i++) {
        char *end;
        vr[i] = strtoul(s, &end, 10);
        if (end == s || (i < N_VRS - 1 ? *end != ',' : *end != '\0')) return 0;
        s = end + 1;
    }
    return 1;
}

static inline int parse_parameters(char *line, Parameters *p)
{
    char *tok = strtok(line + 1, " \t\r\n");
    int i, jkr;
    for (i = 0; i < 6; i++, tok = strtok(NULL, " \t\r\n"))
        if (!tok || !read_bits(tok, &p->p[i])) return 0;
    if (!tok || sscanf(tok, "%d", &jkr) != 1) return 0;
    p->jkr = jkr ? 1 : 0;
    tok = strtok(NULL, " \t\r\n");
    if (!tok || strlen(tok) >= sizeof p->control) return 0;
    strcpy(p->control, tok);
    return 1;
}

static inline int input_index(const char *control)
{
    return strcmp(control, "load") == 0 ? R_FAPP : strcmp(control, "compliant") == 0 ? R_Z
                                                                                    : R_DELTA;
}

#endif
