/* The code the controller adds to a program: linked with the static library,
 * with (-DWITH_CONTROLLER) and without a call into the controller. */
#include "ispkit.h"

#include <stdio.h>

#ifdef WITH_CONTROLLER
static ispkit_controller controller;
#endif

int main(int argc, char **argv) {
    (void)argv;
#ifdef WITH_CONTROLLER
    {
        ispkit_controller_params p;
        ispkit_inputs in = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0};
        ispkit_outputs o;
        char err[128];
        ispkit_controller_params_default(&p);
        p.mode = ISPKIT_MODE_MRAC;
        if (ispkit_controller_init(&controller, &p, 1e-3, err, sizeof err) != ISPKIT_OK) {
            return 1;
        }
        in.w1 = (double)argc;
        ispkit_controller_step(&controller, &in, &o);
        printf("%g\n", o.v);
    }
#else
    printf("%d\n", argc);
#endif
    return 0;
}
