/* Host builds of the firmware application: the plugin markers do nothing. */
#include "fw_app.h"

void fw_mark_tick_begin(void) {}
void fw_mark_tick_end(void) {}
void fw_mark_epoch(void) {}
void fw_mark_task_begin(void) {}
void fw_mark_task_end(void) {}
