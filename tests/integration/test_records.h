/* test_records.h: hand-made vehicle records for the publisher tests (DDS and MQTT), varied
 * enough to exercise every field of the record and its JSON: axle counts from 1 to the
 * maximum, groups, flags, overloads, odd doubles, two lanes. */
#ifndef TEST_RECORDS_H
#define TEST_RECORDS_H

#include "wim/record.h"

/* Record i (0-based) of station; t0_ns is the first record's time. */
void test_make_record(int i, const char *station, int64_t t0_ns, struct wim_vehicle_record *ret);

#endif
