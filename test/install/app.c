/* A user program built against an installed vpms with pkg-config alone:
 *   cc app.c $(pkg-config --cflags --libs vpms)
 * Prints the versions and the status of vpms_init; checks that nothing past
 * the vpms_t object was written. Exit 0 iff vpms_init returned VPMS_OK. */
#include <stdio.h>
#include <string.h>
#include "vpms/vpms.h"

static struct { vpms_t sys; unsigned char guard[8192]; } mem;

int main(void)
{
    vpms_config_t cfg;
    vpms_nav_init_t init = {{6378137.0, 0.0, 0.0}, {0.0, 0.0, 0.0},
                            {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}};
    vpms_config_default(&cfg);
    memset(mem.guard, 0xA5, sizeof mem.guard);
    vpms_status_t st = vpms_init(&mem.sys, &cfg, &init, &init);
    size_t touched = 0;
    for (size_t i = 0; i < sizeof mem.guard; ++i) touched += mem.guard[i] != 0xA5;
    printf("headers %s, library %s, sizeof(vpms_t) %zu: vpms_init -> %s, %zu guard bytes written\n",
           VPMS_VERSION, vpms_version(), sizeof(vpms_t), vpms_status_str(st), touched);
    return st == VPMS_OK && touched == 0 ? 0 : (touched == 0 ? 3 : 4);
}
