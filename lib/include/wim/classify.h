/* wim/classify.h: vehicle classification (TLS 8+1 with its TLS 5+1 grouping, FHWA 13) by the
 * rule tables of the configuration, axle groups, and the weight-limit checks that set the
 * overload flags of a vehicle record. Pure functions of a record and the configuration; the
 * default tables and EU limits are in wim_config_defaults() (docs/configuration.md). */
#ifndef WIM_CLASSIFY_H
#define WIM_CLASSIFY_H

#include <stdbool.h>

#include "wim/config.h"
#include "wim/record.h"

/* Sets r->class_tls, r->class_tls5 and r->class_fhwa from the first matching rule of each
 * scheme (inputs: n_axles, the axles' spacing_m, gvw_kn; the length is the sum of the
 * spacings). A scheme without a match gives its fallback class and sets
 * WIM_FLAG_UNCLASSIFIED, which is cleared when both schemes matched. Returns 0, or -EINVAL
 * for NULL arguments. Rule semantics: docs/configuration.md, section classification. */
int wim_classify(const struct wim_classification_cfg *c, struct wim_vehicle_record *r);

/* Axle groups from the spacings: an axle closer than group_spacing_m to the previous one
 * joins its group (single, tandem, tridem, or longer runs). Fills r->groups (first_axle,
 * n_axles, load_kn; limit_kn 0) and every axle's group index. With more groups than
 * WIM_RECORD_MAX_GROUPS the remaining axles join the last group. */
void wim_group_axles(double group_spacing_m, struct wim_vehicle_record *r);

/* Overload flags against the limits, each only above limit x (1 + tolerance_rel):
 * - WIM_OVERLOAD_AXLE: a single axle above single_axle_kn (drive_axle_kn for the second axle
 *   of the vehicle when it is single); in a tandem or tridem, its heaviest axle above the
 *   group's limit shared equally by its axles (limit_kn / n_axles);
 * - WIM_OVERLOAD_GROUP: a group's load above the limit of its axle count and mean spacing;
 *   where rows of the table touch, the higher limit applies (benefit of the doubt);
 * - WIM_OVERLOAD_GROSS: gvw_kn above gross_kn[n_axles] (0: no limit).
 * Every group's limit_kn is filled in (0 if no row applies) and its load_kn recomputed from
 * its axles. Call wim_group_axles() first; without groups every axle counts as single.
 * The other overload bits of r->overload are kept. */
void wim_check_limits(const struct wim_limits_cfg *l, struct wim_vehicle_record *r);

/* Whether a TLS 8+1 class is a heavy vehicle: Lkw, LkwA, Sattel-Kfz, Bus (the heavy-vehicle
 * calibration term, the accuracy evaluation's heavy-vehicle counts). */
bool wim_class_is_heavy(const char *class_tls);

#endif
