/* motor_test.c - motor test and ESC calibration state machine (see motor_test.h). */
#include "flight/motor_test.h"

#include <string.h>

void mtest_init(mtest_t *m)
{
    memset(m, 0, sizeof(*m)); /* MTEST_IDLE, MTEST_END_NONE, motor 0, no times */
    m->pulse_us = MTEST_OFF_US;
}

bool mtest_active(const mtest_t *m)
{
    return m->phase != MTEST_IDLE;
}

static mtest_result_t mtest_guard(const mtest_guard_t *g)
{
    if (!g->disarmed) {
        return MTEST_ERR_ARMED;
    }
    if (!g->link_ok) {
        return MTEST_ERR_LINK;
    }
    if (!g->throttle_low) {
        return MTEST_ERR_RC;
    }
    return MTEST_OK;
}

mtest_result_t mtest_start(mtest_t *m, const mtest_guard_t *g, int16_t motor, int16_t type,
                           int16_t pulse_us, uint32_t time_us, int16_t count, int16_t top_us,
                           uint32_t now_us)
{
    mtest_result_t r = mtest_guard(g);
    if (r != MTEST_OK) {
        return r;
    }
    if (m->phase != MTEST_IDLE && m->phase != MTEST_RUN) {
        return MTEST_ERR_BUSY; /* ESC calibration running: a motor test would cut into it */
    }
    int16_t n = (count < 1) ? 1 : count;
    if (motor < 1 || count == MTEST_BAD || motor + n - 1 > MTEST_MOTORS) {
        return MTEST_ERR_MOTOR;
    }
    if (type != 0 && type != 1) {
        return MTEST_ERR_TYPE;
    }
    if (pulse_us < MTEST_OFF_US || pulse_us > top_us) {
        return MTEST_ERR_THROTTLE; /* MTEST_BAD is below 1000 */
    }
    if (time_us == 0u) {
        return MTEST_ERR_TIME;
    }
    m->phase = MTEST_RUN;
    m->motor = (uint8_t)(motor - 1);
    m->last = (uint8_t)(motor + n - 2);
    m->pulse_us = (uint16_t)pulse_us;
    m->step_us = time_us;
    m->until_us = now_us + time_us;
    m->end = MTEST_END_NONE;
    return MTEST_OK;
}

mtest_result_t mtest_esc_request(mtest_t *m, const mtest_guard_t *g, uint32_t now_us,
                                 uint16_t *nonce)
{
    mtest_result_t r = mtest_guard(g);
    if (r != MTEST_OK) {
        return r;
    }
    if (m->phase == MTEST_RUN) {
        return MTEST_ERR_BUSY;
    }
    /* A repeated request (a retry, or a second thought mid-way) starts over at 1000 us. The
     * number only has to differ from request to request and be unlikely to be guessed by a
     * confused client: the microsecond clock's low bits, never 0. */
    uint16_t k = (uint16_t)((now_us >> 2) ^ (now_us >> 18) ^ 0x5A3Cu);
    m->nonce = (k == 0u) ? 1u : k;
    m->phase = MTEST_ESC_PENDING;
    m->pulse_us = MTEST_OFF_US;
    m->until_us = now_us + MTEST_ESC_CONFIRM_US;
    m->end = MTEST_END_NONE;
    *nonce = m->nonce;
    return MTEST_OK;
}

mtest_result_t mtest_esc_confirm(mtest_t *m, const mtest_guard_t *g, int32_t nonce,
                                 uint16_t high_us, uint32_t now_us)
{
    if (m->phase != MTEST_ESC_PENDING && m->phase != MTEST_ESC_HIGH) {
        return MTEST_ERR_CONFIRM;
    }
    if (nonce != (int32_t)m->nonce) {
        /* a wrong number mid-way (a confused or stale client, or an abort: -1) ends it */
        mtest_stop(m, MTEST_END_ABORT);
        return MTEST_ERR_CONFIRM;
    }
    mtest_result_t r = mtest_guard(g);
    if (r != MTEST_OK) {
        mtest_stop(m, MTEST_END_ABORT);
        return r;
    }
    if (m->phase == MTEST_ESC_PENDING) {
        m->phase = MTEST_ESC_HIGH;
        m->pulse_us = high_us;
        m->until_us = now_us + MTEST_ESC_HIGH_US;
    } else {
        m->phase = MTEST_ESC_LOW;
        m->pulse_us = MTEST_OFF_US;
        m->until_us = now_us + MTEST_ESC_LOW_US;
    }
    return MTEST_OK;
}

void mtest_stop(mtest_t *m, mtest_end_t why)
{
    if (m->phase != MTEST_IDLE) {
        m->end = (uint8_t)why;
    }
    m->phase = MTEST_IDLE;
    m->pulse_us = MTEST_OFF_US;
}

mtest_end_t mtest_update(mtest_t *m, const mtest_guard_t *g, uint32_t now_us)
{
    if (m->phase == MTEST_IDLE) {
        return MTEST_END_NONE;
    }
    mtest_end_t why = MTEST_END_NONE;
    if (!g->disarmed) {
        why = MTEST_END_ARMING;
    } else if (!g->link_ok) {
        why = MTEST_END_LINK;
    } else if (!g->throttle_low) {
        why = MTEST_END_RC;
    } else if ((int32_t)(now_us - m->until_us) >= 0) {
        switch (m->phase) {
        case MTEST_RUN:
            if (m->motor < m->last) {
                m->motor++; /* next motor of the sequence */
                m->until_us += m->step_us;
                return MTEST_END_NONE;
            }
            why = MTEST_END_DONE;
            break;
        case MTEST_ESC_PENDING:
            why = MTEST_END_CONFIRM;
            break;
        case MTEST_ESC_HIGH:
            /* nobody said the ESCs beeped: the low pulse anyway (never stay high) */
            m->phase = MTEST_ESC_LOW;
            m->pulse_us = MTEST_OFF_US;
            m->until_us = now_us + MTEST_ESC_LOW_US;
            return MTEST_END_NONE;
        default:
            why = MTEST_END_DONE;
            break;
        }
    }
    if (why != MTEST_END_NONE) {
        mtest_stop(m, why);
    }
    return why;
}

bool mtest_output(const mtest_t *m, uint32_t now_us, uint16_t esc[MTEST_MOTORS])
{
    if (m->phase == MTEST_IDLE) {
        return false;
    }
    for (uint8_t i = 0; i < MTEST_MOTORS; i++) {
        esc[i] = MTEST_OFF_US;
    }
    if ((int32_t)(now_us - m->until_us) >= 0) {
        return true; /* past the deadline: off, whatever update has not yet done */
    }
    if (m->phase == MTEST_RUN) {
        esc[m->motor] = m->pulse_us;
    } else if (m->phase == MTEST_ESC_HIGH) {
        for (uint8_t i = 0; i < MTEST_MOTORS; i++) {
            esc[i] = m->pulse_us;
        }
    }
    return true;
}
