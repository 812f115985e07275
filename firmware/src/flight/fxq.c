/* fxq.c - the parameter-time conversions of flight/fxq.h, out of line: they run once per
 * parameter change, and a copy in every module would cost flash. */
#include "flight/fxq.h"

int32_t fxq_from_f_r(float v, int q)
{
    float s = ldexpf(v, q);
    if (!(s < 2147483520.0f)) { /* also NaN */
        return (s > 0.0f) ? INT32_MAX : 0;
    }
    if (s < -2147483520.0f) {
        return -INT32_MAX;
    }
    return (int32_t)((s < 0.0f) ? s - 0.5f : s + 0.5f);
}

int16_t fxq_coef(float v, int q)
{
    int32_t c = fxq_from_f_r(v, q);
    return (int16_t)((c > 32767) ? 32767 : ((c < -32767) ? -32767 : c));
}
