/* glue.c: the C ABI of a compiled gpc controller (controller.h) over the step function that
 * Cranelift generated. Embedded in gpc (src/compile/glue.c) and compiled by `gpc compile`.
 *
 * Every rule here mirrors gpc's Rust code operation for operation, so results are bit for bit
 * the simulator's: the output rule is sim::wheels_from_output, set_goal is inputs::fill_goal,
 * the [v, omega] conversions are RobotParams::body_velocity and wheels_for_velocity. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "controller.h"
#include "gpc_config.h"

/* The generated code (jit::StepFn): returns the length of the raw output vector. Hidden, so
 * only this file's functions are the object's interface. */
extern uint64_t GPC__NATIVE(const double *inputs, double *state, double dt, double *scratch,
                            double *out) __attribute__((visibility("hidden")));

/* The state block is timers, then working memory, then the raw output vector. */
_Static_assert(GPC_STATE_SIZE == 8 * (GPC__STATE_LEN + GPC__SCRATCH_LEN + GPC__OUT_LEN),
               "state block size");
_Static_assert(GPC__INPUTS_READ <= GPC_INPUT_LEN, "the program reads past the input buffer");
/* in5..in8 are one run of six values just before the scan. */
_Static_assert(GPC_IN_ONES + 6 == GPC_IN_SCAN && GPC_IN_DANGER + 1 == GPC_IN_SCAN,
               "constant inputs layout");

size_t gpc_controller_state_size(void) { return GPC_STATE_SIZE; }

void gpc_controller_reset(void *state) {
    double *timers = state;
    /* Only the state cells (timers, records) carry over between steps; the rest is written
     * before it is read. */
    for (size_t i = 0; i < (size_t)GPC__STATE_LEN; i++) timers[i] = 0.0;
}

/* f64::clamp after the NaN test: the comparisons in Rust's order, so -0.0 and the bounds come
 * out exactly as in wheels_from_output. */
static double clean(double x) {
    const double m = GPC_MAX_WHEEL_SPEED;
    if (x != x) return 0.0;
    if (x < -m) x = -m;
    if (x > m) x = m;
    return x;
}

/* The same expressions as RobotParams::body_velocity, evaluated left to right as Rust does:
 * v = (r * 0.5) * (l + r'), omega = (r * (r' - l)) / axle. Inputs are read before either output
 * is written, so wheels and twist may be the same array. */
void gpc_controller_body_velocity(const double wheels[2], double twist[2]) {
    const double l = wheels[0], r = wheels[1];
    const double v = GPC_WHEEL_RADIUS * 0.5 * (l + r);
    const double w = GPC_WHEEL_RADIUS * (r - l) / GPC_AXLE_LENGTH;
    twist[0] = v;
    twist[1] = w;
}

/* RobotParams::wheels_for_velocity: half = (omega * axle) * 0.5, then (v -+ half) / r. */
void gpc_controller_wheels_for_velocity(const double twist[2], double wheels[2]) {
    const double v = twist[0], w = twist[1];
    const double half = w * GPC_AXLE_LENGTH * 0.5;
    wheels[0] = (v - half) / GPC_WHEEL_RADIUS;
    wheels[1] = (v + half) / GPC_WHEEL_RADIUS;
}

void gpc_controller_step_dt(const double *inputs, void *state, double dt, double out[2]) {
    double *s = state;
    double *raw = s + GPC__STATE_LEN + GPC__SCRATCH_LEN;
    uint64_t n = GPC__NATIVE(inputs, s, dt, s + GPC__STATE_LEN, raw);
    if (n == 0) {
        out[0] = 0.0;
        out[1] = 0.0;
    } else if (n == 1) {
        out[0] = out[1] = clean(raw[0]);
    } else {
        out[0] = clean(raw[0]);
        out[1] = clean(raw[1]);
    }
#if GPC_DRIVE_TWIST
    gpc_controller_body_velocity(out, out);
#endif
}

const char *gpc_controller_describe(void) { return GPC__DESCRIBE; }

void gpc_controller_step(const double *inputs, void *state, double out[2]) {
    gpc_controller_step_dt(inputs, state, GPC_DEFAULT_DT, out);
}

void gpc_controller_init_inputs(double *inputs) {
    static const double constants[6] = GPC__CONSTANTS;
    for (size_t i = 0; i < GPC_INPUT_LEN; i++) inputs[i] = 0.0;
    for (size_t i = 0; i < 6; i++) inputs[GPC_IN_ONES + i] = constants[i];
}

void gpc_controller_set_goal(double *inputs, double x, double y) {
    inputs[GPC_IN_GOAL_XYZ] = x;
    inputs[GPC_IN_GOAL_XYZ + 1] = y;
    inputs[GPC_IN_GOAL_XYZ + 2] = 0.0;
    inputs[GPC_IN_GOAL_TAN] = -tan(atan2(y, x));
    inputs[GPC_IN_GOAL_DIST] = hypot(x, y);
}

/* freeHeading (nav-plus): ir::semantics::free_heading, step for step, with the same libm
 * asin and atan2. The generated code calls it by name (jit::FREE_HEADING_SYMBOL). */
#define GPC_FREE_HEADING_FOV 0x1.0c152382d7366p+2 /* 4 * FRAC_PI_3: 240 degrees */
#define GPC_PI 0x1.921fb54442d18p+1
__attribute__((visibility("hidden"))) double gpc_free_heading(const double *s, uint64_t n,
                                                               double look, double width,
                                                               const double *g, uint64_t gn) {
    if (n == 0) return GPC_PI;
    double half = 0.0, step = 0.0;
    if (n > 1) {
        half = GPC_FREE_HEADING_FOV / 2.0;
        step = GPC_FREE_HEADING_FOV / (double)(n - 1);
    }
    int64_t *diff = calloc(n + 1, sizeof *diff);
    if (!diff) return GPC_PI;
    if (width > 0.0) {
        for (uint64_t j = 0; j < n; j++) {
            double r = s[j];
            if (!(r < look)) continue;
            uint64_t m;
            if (r <= width) {
                m = n;
            } else if (n == 1) {
                m = 0;
            } else {
                double q = asin(width / r) / step;
                m = q >= (double)n ? n : (uint64_t)q;
            }
            diff[j >= m ? j - m : 0] += 1;
            uint64_t hi = j + m < n - 1 ? j + m : n - 1;
            diff[hi + 1] -= 1;
        }
    }
    double gx = gn > 0 ? g[0] : 0.0;
    double gy = gn > 1 ? g[1] : 0.0;
    double target = n > 1 ? (half - atan2(gy, gx)) / step : 0.0;
    int64_t covered = 0;
    int found = 0;
    uint64_t best = 0;
    double best_dist = 0.0;
    for (uint64_t k = 0; k < n; k++) {
        covered += diff[k];
        if (covered == 0) {
            double dist = fabs((double)k - target);
            if (!found || dist < best_dist) {
                found = 1;
                best = k;
                best_dist = dist;
            }
        }
    }
    free(diff);
    return found ? -(half - (double)best * step) : GPC_PI;
}

/* sinceBest (nav-plus): ir::semantics::since_best_step on the record's three cells. The
 * generated code calls it by name (jit::SINCE_BEST_SYMBOL). */
__attribute__((visibility("hidden"))) double gpc_since_best(double *c, double a1, double m1,
                                                             double dt) {
    int record = c[2] == 0.0 ? !(a1 != a1) : a1 < c[1] - m1;
    if (record) {
        c[0] = 0.0;
        c[1] = a1;
        c[2] = 1.0;
    } else {
        c[0] += 1.0;
    }
    return c[0] * dt;
}

/* rotate (nav-plus): ir::semantics::rotate of a's first two elements (missing ones read 0),
 * with the same libm sin and cos (jit::ROTATE_SYMBOL). */
__attribute__((visibility("hidden"))) void gpc_rotate(const double *a, uint64_t n, double theta,
                                                       double *out) {
    double a1 = n > 0 ? a[0] : 0.0;
    double a2 = n > 1 ? a[1] : 0.0;
    double s = sin(theta), c = cos(theta);
    out[0] = a1 * c - a2 * s;
    out[1] = a1 * s + a2 * c;
}
