#include "vpms/status.h"

const char *vpms_status_str(vpms_status_t status)
{
    static const char *const names[VPMS_STATUS_COUNT] = {
        "VPMS_OK",         "VPMS_E_NULL",  "VPMS_E_NONFINITE", "VPMS_E_RANGE",
        "VPMS_E_SIZE",     "VPMS_E_TIME",  "VPMS_E_NOT_POSDEF", "VPMS_E_CONFIG",
        "VPMS_E_STATE",    "VPMS_E_GATE",  "VPMS_E_FULL",      "VPMS_E_EMPTY",
        "VPMS_E_FORMAT",   "VPMS_E_ABI",
    };
    if ((unsigned)status >= (unsigned)VPMS_STATUS_COUNT) {
        return "VPMS_E_UNKNOWN";
    }
    return names[status];
}
