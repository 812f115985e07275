/* sil_api.h - everything the Python side may call or read, in one header.
 *
 * The cffi build (build.py) preprocesses this file (with empty standard headers, since cffi knows the
 * standard types) and hands the result to cffi's cdef, so the Python bindings always match the C
 * declarations. Module headers therefore hold declarations only: no inline code.
 */
#ifndef SIL_API_H
#define SIL_API_H

#include "fc.h"
#include "fc_imu.h"
#include "loop.h"
#include "flight/mixer.h"
#include "hal/hal.h"
#include "hal/native/sim.h"
#include "sim/vbus.h"
#include "telemetry/mav.h"
#include "telemetry/mav_auth.h"
#include "telemetry/mav_setup.h"
#include "rx/rc_map.h"
#include "status/status.h"
#include "crypto/sha256.h"

#endif
