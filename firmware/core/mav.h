// The generated MAVLink 2 C library (mavgen, common dialect), configured for the core:
// one channel, 8 signing streams. Every core file reaches MAVLink through this header.
#pragma once

#define MAVLINK_COMM_NUM_BUFFERS 1
#define MAVLINK_MAX_SIGNING_STREAMS 8
#include "mavlink_types.h"
