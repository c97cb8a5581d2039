/*
 * Embedding the generated C: prints f and G of the winged-cone model at trim.
 *
 * Generate the code, then build and run (or `make run`):
 *
 *   dynsurf generate ../../generated/models/winged_cone.rs --lang c -o winged_cone.c
 *   cc -O2 -std=c99 -Wall -Wextra -o main main.c winged_cone.c -lm
 *   ./main
 */
#include <stdio.h>

#include "winged_cone.h"

int main(void)
{
    /* Parameters: nominal values, or any perturbed plant. */
    const winged_cone_params p = WINGED_CONE_PARAMS_DEFAULT;
    /* Caller-owned outputs: y''' = f(x) + G(x) u, G row-major (G[i * NU + j]). */
    double f[WINGED_CONE_F_G_F_LEN];
    double G[WINGED_CONE_F_G_G_LEN];
    int i, j;

    /* The state at trim (V = 15060 ft/s, h = 110000 ft). */
    winged_cone_f_g(winged_cone_x_nominal, &p, f, G);

    for (i = 0; i < WINGED_CONE_NY; i++) {
        printf("f[%d] = %.17g  (%s''')\n", i, f[i], winged_cone_output_names[i]);
    }
    for (i = 0; i < WINGED_CONE_NY; i++) {
        for (j = 0; j < WINGED_CONE_NU; j++) {
            printf("G[%d][%d] = %.17g  (d %s''' / d %s)\n", i, j, G[i * WINGED_CONE_NU + j],
                   winged_cone_output_names[i], winged_cone_input_names[j]);
        }
    }
    return 0;
}
