/* examples/c/main.c: drive a controller compiled with `gpc compile --emit obj` from C.
 *
 *   gpc compile best.tree --emit obj -o controller.o      # also writes controller.h
 *   cc -std=c11 -O2 -I . examples/c/main.c controller.o -lm -o example && ./example
 *
 * Two instances run side by side on the same inputs; B is reset before step 3, so if the tree
 * has an ifGrDelay manoeuvre running, B drops it and A goes on. Each line is
 * `step left_A right_A left_B right_B` in rad/s, %.17g so the numbers read back exactly.
 * tests/compile_controller.rs checks them against gpc's interpreter. */
#include <stdio.h>
#include <stdlib.h>

#include "controller.h"

#define STEPS 6

/* A goal ahead and to the left; an obstacle straight ahead during the first two steps. */
static void sense(double *in, int step, const double wheels[2]) {
    in[GPC_IN_WHEELS] = wheels[0];
    in[GPC_IN_WHEELS + 1] = wheels[1];
    gpc_controller_set_goal(in, 2.0 - 0.1 * step, 1.0);
    for (int j = 0; j < GPC_SCAN_BEAMS; j++)
        in[GPC_IN_SCAN + j] = (j >= 300 && j < 380 && step < 2) ? 0.5 : GPC_LASER_RANGE;
}

int main(void) {
    /* Heap blocks are aligned for double; a static or stack array of double works as well. */
    void *a = malloc(gpc_controller_state_size());
    void *b = malloc(GPC_STATE_SIZE);
    double in[GPC_INPUT_LEN];
    double wa[2] = {0.0, 0.0};
    if (!a || !b) return 1;
    gpc_controller_init_inputs(in);
    gpc_controller_reset(a);
    gpc_controller_reset(b);
    for (int step = 0; step < STEPS; step++) {
        double out_a[2], out_b[2];
        if (step == 3) gpc_controller_reset(b);
        sense(in, step, wa);
        gpc_controller_step(in, a, out_a);
        /* B sees A's wheels too, so both get identical inputs and only their state differs. */
        gpc_controller_step_dt(in, b, GPC_DEFAULT_DT, out_b);
        printf("%d %.17g %.17g %.17g %.17g\n", step, out_a[0], out_a[1], out_b[0], out_b[1]);
        wa[0] = out_a[0];
        wa[1] = out_a[1];
    }
    free(a);
    free(b);
    return 0;
}
