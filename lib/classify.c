/* classify.c: rule-table classification (first match wins), axle grouping and the weight
 * limit checks of wim/classify.h. The tables themselves are configuration (config.c holds
 * the defaults); nothing here knows a class name except through them. */
#include "wim/classify.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* measured spacings are compared with table bounds written to 0.1 m: a rounding error must
 * not move a value across a bound it sits on */
#define EDGE_M 1e-9

static bool in_range(const struct wim_range *r, double v)
{
	return v >= r->min - EDGE_M && v <= r->max + EDGE_M;
}

static int n_axles_of(const struct wim_vehicle_record *r)
{
	if (r->n_axles < 0)
		return 0;
	return r->n_axles > WIM_RECORD_MAX_AXLES ? WIM_RECORD_MAX_AXLES : r->n_axles;
}

static bool rule_matches(const struct wim_class_rule *rule, const struct wim_vehicle_record *r, int n,
			 double length_m)
{
	if (n < rule->axles_min || n > rule->axles_max)
		return false;
	if (!in_range(&rule->gvw_kn, r->gvw_kn) || !in_range(&rule->length_m, length_m))
		return false;
	if (rule->n_spacings > 0) {
		if (rule->n_spacings != n - 1)
			return false;
		for (int i = 0; i < rule->n_spacings; i++)
			if (!in_range(&rule->spacing_m[i], r->axles[i + 1].spacing_m))
				return false;
	}
	/* couplings are looked for behind the first spacing: the first one is the motor
	 * vehicle's wheelbase, however long */
	if (rule->coupling_min_m > 0) {
		bool found = false;
		for (int i = 2; i < n && !found; i++)
			found = r->axles[i].spacing_m >= rule->coupling_min_m - EDGE_M;
		if (!found)
			return false;
	}
	if (rule->coupling_max_absent_m > 0)
		for (int i = 2; i < n; i++)
			if (r->axles[i].spacing_m >= rule->coupling_max_absent_m - EDGE_M)
				return false;
	return true;
}

static const char *scheme_class(const struct wim_class_scheme *s, const struct wim_vehicle_record *r,
				bool *matched)
{
	int n = n_axles_of(r);
	double length_m = 0;
	for (int i = 1; i < n; i++)
		length_m += r->axles[i].spacing_m;
	for (int i = 0; i < s->n_rules && i < WIM_CFG_MAX_RULES; i++)
		if (rule_matches(&s->rules[i], r, n, length_m)) {
			*matched = true;
			return s->rules[i].cls;
		}
	*matched = false;
	return s->fallback;
}

int wim_classify(const struct wim_classification_cfg *c, struct wim_vehicle_record *r)
{
	if (!c || !r)
		return -EINVAL;
	bool tls_ok, fhwa_ok;
	const char *tls = scheme_class(&c->tls, r, &tls_ok);
	const char *fhwa = scheme_class(&c->fhwa, r, &fhwa_ok);
	snprintf(r->class_tls, sizeof(r->class_tls), "%s", tls);
	/* the configuration check guarantees a group for every class; keep the 8+1 name if not */
	const char *tls5 = tls;
	for (int k = 0; k < c->n_tls5 && k < (int)WIM_ARRAY_SIZE(c->tls5_from); k++)
		if (!strcmp(c->tls5_from[k], tls)) {
			tls5 = c->tls5_to[k];
			break;
		}
	snprintf(r->class_tls5, sizeof(r->class_tls5), "%s", tls5);
	r->class_fhwa = (int)strtol(fhwa, NULL, 10);
	if (tls_ok && fhwa_ok)
		r->flags &= ~(uint32_t)WIM_FLAG_UNCLASSIFIED;
	else
		r->flags |= WIM_FLAG_UNCLASSIFIED;
	return 0;
}

void wim_group_axles(double group_spacing_m, struct wim_vehicle_record *r)
{
	int n = n_axles_of(r);
	r->n_groups = 0;
	for (int i = 0; i < n; i++) {
		struct wim_axle_record *a = &r->axles[i];
		bool joins = i > 0 && a->spacing_m < group_spacing_m;
		if (!joins && r->n_groups < WIM_RECORD_MAX_GROUPS) {
			r->groups[r->n_groups++] = (struct wim_group_record){ .first_axle = i };
		}
		struct wim_group_record *g = &r->groups[r->n_groups - 1];
		g->n_axles++;
		g->load_kn += a->load_kn;
		a->group = r->n_groups - 1;
	}
}

static double group_limit_kn(const struct wim_limits_cfg *l, int n_axles, double spacing_m)
{
	double lim = 0;
	for (int i = 0; i < l->n_groups && i < (int)WIM_ARRAY_SIZE(l->groups); i++) {
		const struct wim_group_limit *g = &l->groups[i];
		if (g->n_axles == n_axles && spacing_m >= g->spacing_min_m - EDGE_M &&
		    spacing_m <= g->spacing_max_m + EDGE_M && g->limit_kn > lim)
			lim = g->limit_kn;
	}
	return lim;
}

static uint32_t check_group(const struct wim_limits_cfg *l, const struct wim_vehicle_record *r,
			    struct wim_group_record *g, double f)
{
	uint32_t ov = 0;
	int first = g->first_axle, n = g->n_axles;
	double heaviest = 0, load = 0;
	for (int i = first; i < first + n; i++) {
		load += r->axles[i].load_kn;
		if (r->axles[i].load_kn > heaviest)
			heaviest = r->axles[i].load_kn;
	}
	g->load_kn = load;
	if (n == 1) {
		g->limit_kn = first == 1 ? l->drive_axle_kn : l->single_axle_kn;
		if (load > g->limit_kn * f)
			ov |= WIM_OVERLOAD_AXLE;
		return ov;
	}
	double spacing_m = 0;
	for (int i = first + 1; i < first + n; i++)
		spacing_m += r->axles[i].spacing_m;
	spacing_m /= n - 1;
	g->limit_kn = group_limit_kn(l, n, spacing_m);
	if (g->limit_kn > 0) {
		if (load > g->limit_kn * f)
			ov |= WIM_OVERLOAD_GROUP;
		if (heaviest > g->limit_kn / n * f)
			ov |= WIM_OVERLOAD_AXLE;
	} else if (heaviest > l->single_axle_kn * f) {
		/* no limit for this group (no rule for its axles and spacing, or the axles beyond
		 * the record's last group): no axle may carry more than a single one */
		ov |= WIM_OVERLOAD_AXLE;
	}
	return ov;
}

void wim_check_limits(const struct wim_limits_cfg *l, struct wim_vehicle_record *r)
{
	int n = n_axles_of(r);
	double f = 1.0 + l->tolerance_rel;
	uint32_t ov = 0;
	r->overload &= ~(uint32_t)(WIM_OVERLOAD_AXLE | WIM_OVERLOAD_GROUP | WIM_OVERLOAD_GROSS);
	if (r->n_groups > 0) {
		for (int g = 0; g < r->n_groups && g < WIM_RECORD_MAX_GROUPS; g++) {
			struct wim_group_record *gr = &r->groups[g];
			if (gr->first_axle < 0 || gr->n_axles < 1 || gr->first_axle + gr->n_axles > n)
				continue;
			ov |= check_group(l, r, gr, f);
		}
	} else {
		for (int i = 0; i < n; i++) {
			struct wim_group_record single = { .first_axle = i, .n_axles = 1 };
			ov |= check_group(l, r, &single, f);
		}
	}
	if (n < (int)WIM_ARRAY_SIZE(l->gross_kn) && l->gross_kn[n] > 0 && r->gvw_kn > l->gross_kn[n] * f)
		ov |= WIM_OVERLOAD_GROSS;
	r->overload |= ov;
}

bool wim_class_is_heavy(const char *class_tls)
{
	static const char *const heavy[] = { "Lkw", "LkwA", "Sattel-Kfz", "Bus" };
	for (size_t i = 0; i < sizeof(heavy) / sizeof(heavy[0]); i++)
		if (!strcmp(class_tls, heavy[i]))
			return true;
	return false;
}
