/* Library version, ABI tag and the ABI-checked entry point of vpms_init. */
#include <stddef.h>
#include <stdint.h>

#include "vpms/version.h"
#include "vpms/vpms.h"

const char *vpms_version(void)
{
    return VPMS_VERSION;
}

uint64_t vpms_abi_tag(void)
{
    return VPMS_ABI_TAG;
}

vpms_status_t vpms_init_abi(vpms_t *sys, const vpms_config_t *cfg, const vpms_nav_init_t *init1,
                            const vpms_nav_init_t *init2, uint64_t abi_tag, size_t sys_size)
{
    /* Checked before anything else, sys included: with another VPMS_QUEUE_LEN
     * the caller's object is smaller or larger than the one written here. */
    if (abi_tag != VPMS_ABI_TAG || sys_size != sizeof(vpms_t)) {
        return VPMS_E_ABI;
    }
    return (vpms_init)(sys, cfg, init1, init2);
}
