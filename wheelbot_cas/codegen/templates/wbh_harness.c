#include <stddef.h>
#include "wheelbot_positioning.h"
#include "wheelbot_avoidance.h"

void wbh_positioning_many(int n, const wb_real *states, const wheelbot_positioning_params *p, wb_real *out, int *rc)
{
    int i;
    for (i = 0; i < n; ++i) rc[i] = wheelbot_positioning_step(states + 4 * i, p + i, out + 3 * i);
}

void wbh_avoidance_many(int n, const wb_real *states, const wheelbot_avoidance_params *p, wb_real *out, int *rc)
{
    int i;
    for (i = 0; i < n; ++i) rc[i] = wheelbot_avoidance_step(states + 3 * i, p + i, out + 2 * i);
}

/* Latency loop: reps calls cycling through n states with one parameter struct (what a control
   loop does: one step per period with the struct it holds). */
wb_real wbh_positioning_repeat(long reps, int n, const wb_real *states, const wheelbot_positioning_params *p)
{
    long k;
    int j = 0;
    wb_real out[3], acc = 0;
    for (k = 0; k < reps; ++k) { /* a counter, not k % n: a 64-bit division costs as much as a libm call */
        wheelbot_positioning_step(states + 4 * j, p, out);
        acc += out[0];
        if (++j == n) j = 0;
    }
    return acc;
}

wb_real wbh_avoidance_repeat(long reps, int n, const wb_real *states, const wheelbot_avoidance_params *p)
{
    long k;
    int j = 0;
    wb_real out[2], acc = 0;
    for (k = 0; k < reps; ++k) { /* a counter, not k % n: a 64-bit division costs as much as a libm call */
        wheelbot_avoidance_step(states + 3 * j, p, out);
        acc += out[0];
        if (++j == n) j = 0;
    }
    return acc;
}

long wbh_layout(int which)
{
    switch (which) {
    case 0: return (long)sizeof(wheelbot_positioning_params);
    case 1: return (long)sizeof(wheelbot_avoidance_params);
    case 2: return (long)offsetof(wheelbot_avoidance_params, n_obstacles);
    case 3: return (long)offsetof(wheelbot_avoidance_params, obstacles);
    case 4: return (long)sizeof(wheelbot_obstacle);
    default: return -1;
    }
}
